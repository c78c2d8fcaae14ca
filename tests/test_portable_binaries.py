"""The packaged binaries: stripped of debug info (the symbol table stays) and small, portable (the newest GLIBC symbol version they need
is at most 2.17, read from the ELF `.gnu.version_r` section with pyelftools, as auditwheel reads
it), and bit for bit the same closed loop as a native build of the same sources.

The native build is the release library that `cargo test --workspace --release` links
(target/release/lib*.so: the host's linker and glibc, with debug info); a native FMU is the packaged
one with its binary replaced by that library (same table, so the same GUID).
"""

from __future__ import annotations

import io
import os
import subprocess
import zipfile
from pathlib import Path

import numpy as np
import pytest
from elftools.elf.elffile import ELFFile
from elftools.elf.gnuversions import GNUVerNeedSection

from conftest import REPO_ROOT
from truckroll.cosim import run_closed_loop
from truckroll.scenarios import CONTROLLER_BY_NAME, SCENARIOS

MAX_GLIBC = (2, 17)
MAX_BYTES = 3 * 1024 * 1024
LIB_NAMES = {"TruckPlant": "fmu_plant", "RolloverController": "fmu_controller"}


def binary_of(fmu: Path) -> bytes:
    with zipfile.ZipFile(fmu) as z:
        return z.read(f"binaries/linux64/{fmu.stem}.so")


def glibc_versions(elf_bytes: bytes) -> set[tuple[int, ...]]:
    """Every GLIBC_x.y version the library requires (its verneed entries), as auditwheel's
    elf_find_versioned_symbols reads them."""
    elf = ELFFile(io.BytesIO(elf_bytes))
    out = set()
    for sec in elf.iter_sections():
        if isinstance(sec, GNUVerNeedSection):
            for _verneed, auxiliaries in sec.iter_versions():
                for aux in auxiliaries:
                    if aux.name.startswith("GLIBC_") and aux.name[6:].replace(".", "").isdigit():
                        out.add(tuple(int(x) for x in aux.name[6:].split(".")))
    return out


def test_newest_glibc_version_is_at_most_2_17(any_fmu):
    versions = glibc_versions(binary_of(any_fmu))
    assert versions, f"{any_fmu.name}: no GLIBC version requirements found (not a glibc-linked ELF?)"
    newest = max(versions)
    print(f"{any_fmu.stem}: newest GLIBC version needed {'.'.join(map(str, newest))}")
    assert newest <= MAX_GLIBC, f"{any_fmu.name} needs GLIBC_{'.'.join(map(str, newest))} > 2.17"


def native_library(model_identifier: str) -> Path:
    """target/release/lib<name>.so, built (a no-op after `cargo test --release`) if needed."""
    subprocess.run(
        ["cargo", "build", "--release", "--lib", "-p", "fmu-plant", "-p", "fmu-controller"],
        cwd=REPO_ROOT, check=True, capture_output=True, timeout=1800,
    )
    return REPO_ROOT / "target" / "release" / f"lib{LIB_NAMES[model_identifier]}.so"


def test_the_check_sees_a_native_build_s_glibc(any_fmu):
    """The reader is not blind: this machine's native build needs this machine's newer glibc."""
    libc = os.confstr("CS_GNU_LIBC_VERSION") or ""
    host = tuple(int(x) for x in libc.split()[-1].split(".")[:2]) if libc.startswith("glibc") else (0, 0)
    if host < (2, 34):
        pytest.skip(f"host {libc!r}: a native build may need no version above 2.17")
    versions = glibc_versions(native_library(any_fmu.stem).read_bytes())
    assert max(versions) > MAX_GLIBC, versions


def test_binaries_are_stripped_and_small(any_fmu):
    data = binary_of(any_fmu)
    print(f"{any_fmu.stem}: {len(data)} bytes")
    assert len(data) <= MAX_BYTES, f"{any_fmu.name}: {len(data)} bytes > 3 MB"
    elf = ELFFile(io.BytesIO(data))
    names = [s.name for s in elf.iter_sections()]
    assert not [n for n in names if n.startswith(".debug")], names
    # What is left on purpose: the symbol table (function names for valgrind and profilers).
    assert ".symtab" in names
    # The FMI entry points are still exported (the dynamic symbol table stays).
    dynsym = {s.name for s in elf.get_section_by_name(".dynsym").iter_symbols()}
    assert {"fmi2Instantiate", "fmi2DoStep", "fmi2GetReal"} <= dynsym


def native_fmu(packaged: Path, out_dir: Path) -> Path:
    """A copy of `packaged` with the native release library as its binary."""
    out = out_dir / packaged.name
    so_name = f"binaries/linux64/{packaged.stem}.so"
    with zipfile.ZipFile(packaged) as src, zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as dst:
        for info in src.infolist():
            data = native_library(packaged.stem).read_bytes() if info.filename == so_name else src.read(info)
            dst.writestr(info, data)
    return out


@pytest.mark.parametrize("scenario,controller", [("S1", "MPC"), ("S3", "MPC"), ("S2", "LQC")])
def test_portable_and_native_builds_give_identical_closed_loops(plant_fmu, controller_fmu, tmp_path,
                                                                scenario, controller):
    native_plant = native_fmu(plant_fmu, tmp_path)
    native_ctrl = native_fmu(controller_fmu, tmp_path)
    assert binary_of(native_plant) != binary_of(plant_fmu)  # really two builds
    sc, cfg = SCENARIOS[scenario], CONTROLLER_BY_NAME[controller]
    portable = run_closed_loop(plant_fmu, controller_fmu, sc, cfg, t_end=8.0)
    native = run_closed_loop(native_plant, native_ctrl, sc, cfg, t_end=8.0)
    assert sorted(portable) == sorted(native)
    differ = [k for k in portable if k != "solve_time"
              and not np.array_equal(np.asarray(portable[k]), np.asarray(native[k]), equal_nan=True)]
    assert not differ, f"{scenario}/{controller}: portable and native differ in {differ}"
    assert np.max(np.abs(portable["LTR"])) > 0.1  # a run that did something
