"""Load/unload cycles of both packaged FMUs under valgrind: no memory lost when the library goes.

Importers load and unload an FMU's library once per run (fmpy unloads it in fmi2FreeInstance), so
whatever the library allocates and keeps in a static is lost for good at each dlclose: its only
pointer is unmapped with the library, and valgrind reports it as "definitely lost". The driver
tests/memcheck/load_unload.c (plain C, compiled here with `cc`) runs N cycles of dlopen ->
fmi2Instantiate -> initialization (an output read in Initialization Mode) -> steps -> fmi2Terminate
-> fmi2FreeInstance -> dlclose and checks after each dlclose that the library really was unmapped
(a library kept loaded would hide a leak as "still reachable").

Oracle: valgrind's leak summary after N = 1 and N = 20 cycles: 0 bytes definitely and indirectly
lost (before the fix: about 16 KB per cycle for the plant and 19.5 KB for the controller, the
variable table in a OnceLock and std's stdout buffer that the QP solver touches), and no memory
error. N = 1 runs the packaged binary itself (valgrind names the functions of a loss record);
N = 20 a copy with the debug sections removed (objcopy --strip-debug; same code), since valgrind
reads a library's debug information at every load and that would dominate the run time.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import zipfile
from pathlib import Path

import pytest
from fmpy import read_model_description

REPO_ROOT = Path(__file__).resolve().parent.parent
DRIVER_SRC = REPO_ROOT / "tests" / "memcheck" / "load_unload.c"
#: the Real output read in Initialization Mode and after the steps
OUTPUT = {"TruckPlant": "Fz_fl", "RolloverController": "LTR_est"}
STEPS = 2

pytestmark = pytest.mark.skipif(
    shutil.which("valgrind") is None or shutil.which("cc") is None,
    reason="needs valgrind and a C compiler (Debian: apt-get install valgrind gcc; .ci/run installs valgrind)",
)


@pytest.fixture(scope="module")
def driver(tmp_path_factory) -> Path:
    exe = tmp_path_factory.mktemp("memcheck") / "load_unload"
    cmd = ["cc", "-O1", "-g", "-Wall", "-Wextra", "-o", str(exe), str(DRIVER_SRC), "-ldl"]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    assert proc.returncode == 0, f"{' '.join(cmd)}:\n{proc.stderr}"
    return exe


@pytest.fixture(scope="module", params=sorted(OUTPUT))
def unpacked(request, tmp_path_factory, fmu_paths):
    """(model, binary, debug-stripped copy, GUID, value reference of the output read)."""
    model = request.param
    fmu = fmu_paths[model]
    d = tmp_path_factory.mktemp(f"unload-{model}")
    with zipfile.ZipFile(fmu) as z:
        z.extractall(d)
    so = d / "binaries" / "linux64" / f"{model}.so"
    assert so.is_file(), f"{fmu}: no binaries/linux64/{model}.so"
    lean = d / f"{model}-nodebug.so"
    objcopy = shutil.which("objcopy")
    if objcopy is None:
        shutil.copy2(so, lean)
    else:
        subprocess.run([objcopy, "--strip-debug", str(so), str(lean)], check=True)
    md = read_model_description(str(fmu))
    (var,) = [v for v in md.modelVariables if v.name == OUTPUT[model]]
    assert var.causality == "output" and var.type == "Real"
    return model, so, lean, md.guid, var.valueReference


def lost_bytes(log: str, kind: str) -> int:
    """Bytes valgrind reports as `kind` lost (0 when every heap block was freed)."""
    if "All heap blocks were freed" in log:
        return 0
    m = re.search(rf"{kind} lost: ([\d,]+) bytes in ([\d,]+) blocks", log)
    assert m, f"no '{kind} lost' line in the valgrind log:\n{log[-3000:]}"
    return int(m.group(1).replace(",", ""))


@pytest.mark.parametrize("cycles", [1, 20])
def test_load_unload_loses_nothing(cycles, unpacked, driver, tmp_path):
    model, so, lean, guid, vr = unpacked
    binary = so if cycles == 1 else lean
    log_path = tmp_path / f"valgrind-{model}-{cycles}.log"
    cmd = [
        "valgrind",
        "--leak-check=full",
        "--keep-debuginfo=yes",  # name the functions of an unloaded library in a loss record
        "--errors-for-leak-kinds=definite,indirect",
        "--error-exitcode=99",
        f"--log-file={log_path}",
        str(driver),
        str(binary),
        guid,
        str(vr),
        str(cycles),
        str(STEPS),
    ]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=900)
    log = log_path.read_text()
    summary = [l.split("== ", 1)[-1] for l in log.splitlines() if re.search(r"lost:|reachable:|ERROR SUMMARY|in use at exit", l)]
    print(f"{model}, {cycles} cycle(s):\n" + "\n".join(summary))
    assert f"cycles {cycles} ok" in proc.stdout, f"driver failed (exit {proc.returncode}):\n{proc.stdout}{proc.stderr}"
    definite, indirect = lost_bytes(log, "definitely"), lost_bytes(log, "indirectly")
    assert (definite, indirect) == (0, 0), (
        f"{model}: {definite} bytes definitely and {indirect} indirectly lost after {cycles} load/unload "
        f"cycle(s):\n{log[-8000:]}"
    )
    assert re.search(r"ERROR SUMMARY: 0 errors", log), log[-6000:]
    assert proc.returncode == 0, f"valgrind exit {proc.returncode}:\n{log[-6000:]}"
