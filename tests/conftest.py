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
    """An FMU extracted once per test session, with its model description."""

    def __init__(self, identifier):
        self.path = fmu_path(identifier)
        self.dir = extract(str(self.path), unzipdir=tempfile.mkdtemp(prefix=f"{identifier}-"))
        self.md = read_model_description(str(self.path))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.var = {v.name: v for v in self.md.modelVariables}

    def cleanup(self):
        shutil.rmtree(self.dir, ignore_errors=True)


@pytest.fixture(scope="session")
def plant_fmu():
    u = Unpacked("ArmPlant")
    yield u
    u.cleanup()


@pytest.fixture(scope="session")
def controller_fmu():
    u = Unpacked("PrcController")
    yield u
    u.cleanup()


@pytest.fixture(scope="session")
def root():
    return ROOT
