"""Random-sequence fuzzing and memory checking of the FMI 2.0 C ABI of both packaged FMUs.

The fuzzer is the separate cargo project tests/fmi-fuzz (built here, release profile, its own
target dir). It dlopens the FMU's shared library and drives the exported fmi2* functions in
process with seeded random call sequences, checking the oracles listed in
tests/fmi-fuzz/src/exec/mod.rs (no crash or hang, valid statuses, no non-finite Real after an OK
get, an argument error returns fmi2Error and changes nothing, an OK step advances the time
exactly). Every file in tests/fmi-fuzz/regressions/ is replayed first; a new failure is
minimized and written to the test's temporary folder (named in the failure message), and into
regressions/ only on request: FUZZ_PROMOTE=1 (passed on as the fuzzer's --promote).

Short mode (default, `make test`): 20,000 fuzzed calls per FMU; 100 valgrind lifecycles of
20 steps each. Long mode (FUZZ_LONG=1): 100,000 calls per FMU; 100 lifecycles of 1,000 steps.
FUZZ_SEED overrides the seed.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parent.parent
FUZZ_DIR = REPO_ROOT / "tests" / "fmi-fuzz"
FUZZ_BIN = FUZZ_DIR / "target" / "release" / "fmi-fuzz"

LONG = os.environ.get("FUZZ_LONG", "") not in ("", "0")
CALLS = 100_000 if LONG else 20_000
SEED = int(os.environ.get("FUZZ_SEED", "20261212"))
PROMOTE = os.environ.get("FUZZ_PROMOTE", "") not in ("", "0")
LIFECYCLES = 100
LIFECYCLE_STEPS = 1000 if LONG else 20
MODELS = ["TruckPlant", "RolloverController"]


@pytest.fixture(scope="session")
def fuzz_bin() -> Path:
    """`cargo build --release` of tests/fmi-fuzz (not a workspace member)."""
    cmd = ["cargo", "build", "--release", "--manifest-path", str(FUZZ_DIR / "Cargo.toml")]
    proc = subprocess.run(cmd, cwd=REPO_ROOT, capture_output=True, text=True)
    if proc.returncode != 0:
        pytest.fail(f"{' '.join(cmd)} failed:\n{proc.stderr[-6000:]}", pytrace=False)
    return FUZZ_BIN


def summary(stdout: str) -> dict:
    lines = [l for l in stdout.splitlines() if l.startswith("SUMMARY ")]
    assert lines, f"fmi-fuzz printed no SUMMARY line:\n{stdout[-4000:]}"
    return json.loads(lines[-1][len("SUMMARY ") :])


@pytest.mark.parametrize("model", MODELS)
def test_fuzz_random_call_sequences(model, fuzz_bin, fmu_paths, tmp_path):
    fmu = fmu_paths[model]
    out_dir = tmp_path / "fuzz-failures"
    cmd = [str(fuzz_bin), "--fmu", str(fmu), "--calls", str(CALLS), "--seed", str(SEED),
           "--regressions", str(FUZZ_DIR / "regressions"), "--out", str(out_dir)]
    if PROMOTE:
        cmd.append("--promote")
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=3600)
    out = proc.stdout
    print(out)  # totals and histogram, shown with -rA / -s
    s = summary(out)
    assert s["calls"] >= CALLS, f"only {s['calls']} fuzzed calls"
    # every fmi2 status kind that a correct FMU produces for hostile input shows up
    ok, _warning, discard, error, fatal, pending = s["statuses"]
    assert ok > 0 and error > 0 and discard > 0
    assert fatal == 0 and pending == 0
    # the sequences reach deep states: each of these calls both succeeded and was refused
    hist = s["histogram"]
    for fn in ["fmi2DoStep", "fmi2GetReal", "fmi2SetReal", "fmi2ExitInitializationMode", "fmi2GetFMUstate",
               "fmi2SetFMUstate", "fmi2SerializeFMUstate", "fmi2DeSerializeFMUstate", "fmi2Reset"]:
        assert hist[fn][0] > 0 and hist[fn][3] > 0, f"{fn}: statuses {hist[fn]} (OK and Error both expected)"
    assert hist["fmi2DoStep"][0] >= CALLS // 50, f"only {hist['fmi2DoStep'][0]} successful steps"
    problems = "\n".join(f"  {f['kind']} in {f['func']} ({f['file']}): {f['msg'][:500]}" for f in s["failures"])
    assert proc.returncode == 0 and not s["failures"], (
        f"{model}: {len(s['failures'])} failure(s) "
        f"({s['crashes']} crashes, {s['hangs']} hangs; {s['regressions_failing']} of "
        f"{s['regressions_replayed']} regressions still failing), minimized sequences in {out_dir} "
        f"(FUZZ_PROMOTE=1 keeps them in tests/fmi-fuzz/regressions), replay with "
        f"`{FUZZ_BIN} --fmu {fmu} --replay FILE`:\n{problems}\n--- output tail ---\n{out[-3000:]}"
    )


@pytest.mark.parametrize("model", MODELS)
def test_lifecycle_native(model, fuzz_bin, fmu_paths):
    """The valgrind sequence without valgrind: every call fmi2OK, outputs finite."""
    cmd = [str(fuzz_bin), "--fmu", str(fmu_paths[model]), "--lifecycle", "5", "--steps", "200"]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "all fmi2OK" in proc.stdout


@pytest.mark.parametrize("model", MODELS)
def test_lifecycle_concurrent_threads(model, fuzz_bin, fmu_paths):
    """4 threads, each with its own instances, at the same time: every call fmi2OK and every
    thread reads exactly the outputs of the single-threaded run (checksum of the bits of all
    Real outputs but the wall-clock solve_time): no shared mutable state between instances."""

    def run(threads: int) -> str:
        cmd = [str(fuzz_bin), "--fmu", str(fmu_paths[model]), "--lifecycle", "3", "--steps", "300", "--threads", str(threads)]
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
        assert proc.returncode == 0, proc.stdout + proc.stderr
        m = re.search(r"output checksum ([0-9a-f]{8})", proc.stdout)
        assert m, proc.stdout
        return m.group(1)

    assert run(4) == run(1)


def loss_records(log: str) -> list[tuple[str, str]]:
    """(kind, stack) of each valgrind loss record."""
    out = []
    blocks = re.split(r"\n==\d+== \n", log)
    for b in blocks:
        m = re.search(r"are (definitely|indirectly|possibly) lost in loss record", b)
        if m:
            out.append((m.group(1), b))
    return out


@pytest.mark.skipif(shutil.which("valgrind") is None, reason="valgrind is not installed (Debian: apt-get install valgrind; .ci/run installs it)")
@pytest.mark.parametrize("model", MODELS)
def test_lifecycle_under_valgrind(model, fuzz_bin, fmu_paths):
    """100 x (instantiate, initialize, steps, FMU state get/set/serialize/deserialize, reset,
    re-initialize, terminate, free) under memcheck: no invalid access, no lost block of any kind.
    The library is kept loaded at exit so that the report can name the FMU's functions; its
    variable table is freed with the last instance (fmi2's SharedInfo), so nothing of the FMU is
    even "possibly lost"; "still reachable" (the dynamic loader's) is reported, not counted.
    Unloading is tested by test_unload_memcheck.py."""
    log_path = FUZZ_DIR / "target" / f"valgrind-{model}.log"
    cmd = [
        "valgrind",
        "--leak-check=full",
        "--errors-for-leak-kinds=definite,indirect",
        "--error-exitcode=99",
        f"--log-file={log_path}",
        str(fuzz_bin),
        "--fmu",
        str(fmu_paths[model]),
        "--lifecycle",
        str(LIFECYCLES),
        "--steps",
        str(LIFECYCLE_STEPS),
    ]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=7200)
    log = log_path.read_text()
    summary_lines = [l.split("== ", 1)[-1] for l in log.splitlines() if re.search(r"(lost|reachable|suppressed):|ERROR SUMMARY|heap usage|in use at exit", l)]
    print(proc.stdout + "\n".join(summary_lines))
    assert proc.returncode == 0, f"valgrind exit {proc.returncode}:\n{proc.stdout}{proc.stderr}\n{log[-6000:]}"
    assert "all fmi2OK" in proc.stdout
    assert re.search(r"ERROR SUMMARY: 0 errors", log), log[-6000:]
    no_leaks = "All heap blocks were freed" in log
    assert no_leaks or re.search(r"definitely lost: 0 bytes in 0 blocks", log), log[-6000:]
    assert no_leaks or re.search(r"indirectly lost: 0 bytes in 0 blocks", log), log[-6000:]
    for kind, stack in loss_records(log):
        pytest.fail(f"unexpected {kind} lost block:\n{stack}")
