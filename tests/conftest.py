"""Shared fixtures: the packaged FMUs (built by tests/run.sh before pytest runs)."""
import os
import pathlib
import shutil
import tempfile

import pytest
from fmpy import extract, read_model_description

ROOT = pathlib.Path(__file__).resolve().parent.parent
FMU_DIR = ROOT / "target" / "fmu"


def fmu_path(identifier):
    path = FMU_DIR / f"{identifier}.fmu"
    if not path.exists():
        pytest.fail(f"{path} is missing: run `cargo run --release -- package` first (tests/run.sh does)")
    return path


class Unpacked:
    """An FMU extracted into a temporary folder, with its model description: a packaged FMU
    by model identifier (`Unpacked("ArmPlant")`: target/fmu/ArmPlant.fmu) or any .fmu by
    path. The folder is the caller's to remove: `cleanup()`, or `with Unpacked(...) as u:`."""

    def __init__(self, fmu):
        self.path = fmu if isinstance(fmu, pathlib.Path) else fmu_path(fmu)
        self.md = read_model_description(str(self.path))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.var = {v.name: v for v in self.md.modelVariables}
        self.dir = tempfile.mkdtemp(prefix=f"{self.path.stem}-")
        try:
            extract(str(self.path), unzipdir=self.dir)
        except BaseException:
            self.cleanup()
            raise

    def cleanup(self):
        shutil.rmtree(self.dir, ignore_errors=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.cleanup()


@pytest.fixture(scope="session")
def plant_fmu():
    with Unpacked("ArmPlant") as u:
        yield u


@pytest.fixture(scope="session")
def controller_fmu():
    with Unpacked("PrcController") as u:
        yield u


@pytest.fixture(scope="session")
def root():
    return ROOT
