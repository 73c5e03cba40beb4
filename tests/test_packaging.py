"""The packaged archives: layout, modelDescription identical to the committed copy, and
only the fmi2* functions exported from the shared libraries."""
import pathlib
import subprocess
import zipfile

import pytest

from conftest import ROOT, fmu_path

IDENTIFIERS = ["ArmPlant", "PrcController"]


def packaged(identifier):
    return fmu_path(identifier)


@pytest.mark.parametrize("identifier", IDENTIFIERS)
def test_archive_layout_and_model_description(identifier):
    with zipfile.ZipFile(packaged(identifier)) as z:
        names = set(z.namelist())
        assert "modelDescription.xml" in names
        assert f"binaries/linux64/{identifier}.so" in names
        assert "documentation/index.html" in names
        xml = z.read("modelDescription.xml").decode()
    committed = (ROOT / "modelDescription" / f"{identifier}.xml").read_text()
    assert xml == committed, f"packaged modelDescription.xml differs from modelDescription/{identifier}.xml"
    assert f'modelIdentifier="{identifier}"' in xml
    assert 'generationTool="prc-fmu ' in xml


@pytest.mark.parametrize("identifier", IDENTIFIERS)
def test_only_fmi2_functions_are_exported(identifier, tmp_path):
    with zipfile.ZipFile(packaged(identifier)) as z:
        z.extract(f"binaries/linux64/{identifier}.so", tmp_path)
    so = tmp_path / "binaries" / "linux64" / f"{identifier}.so"
    out = subprocess.run(["nm", "-D", "--defined-only", str(so)], check=True, capture_output=True, text=True).stdout
    symbols = [line.split()[-1] for line in out.splitlines() if line.strip()]
    exported = [s for s in symbols if not s.startswith("fmi2")]
    assert exported == [], f"unexpected exports: {exported}"
    expected = {
        "fmi2GetTypesPlatform", "fmi2GetVersion", "fmi2SetDebugLogging", "fmi2Instantiate", "fmi2FreeInstance",
        "fmi2SetupExperiment", "fmi2EnterInitializationMode", "fmi2ExitInitializationMode", "fmi2Terminate",
        "fmi2Reset", "fmi2GetReal", "fmi2GetInteger", "fmi2GetBoolean", "fmi2GetString", "fmi2SetReal",
        "fmi2SetInteger", "fmi2SetBoolean", "fmi2SetString", "fmi2GetFMUstate", "fmi2SetFMUstate",
        "fmi2FreeFMUstate", "fmi2SerializedFMUstateSize", "fmi2SerializeFMUstate", "fmi2DeSerializeFMUstate",
        "fmi2GetDirectionalDerivative", "fmi2SetRealInputDerivatives", "fmi2GetRealOutputDerivatives",
        "fmi2DoStep", "fmi2CancelStep", "fmi2GetStatus", "fmi2GetRealStatus", "fmi2GetIntegerStatus",
        "fmi2GetBooleanStatus", "fmi2GetStringStatus",
    }
    assert set(symbols) == expected
