"""target/fmu/ArmPrc.ssp, the closed loop as an SSP package.

- the SSD and both parameter sets validate against the SSP 1.0 schemas fmpy ships;
- the sets hold what they say: Table 1 = the FMU's own start values, robust = Table 1
  with the PrcController parameters of systems/robust.toml;
- `cosim run ArmPrc.ssp` gives the CSV of systems/arm_prc.toml bit for bit, and
  `--parameter-set robust` that of systems/robust.toml;
- fmpy's SSP master (fmpy.ssp.simulation.simulate_ssp) runs it to the stop time, and what
  its start (every connector at 0.0) and its time stamps (the step's start) imply holds
  exactly: each FMU, replayed by cosim with the inputs fmpy's master gave it, produces
  fmpy's rows one communication point later, bit for bit;
- an SSP in the style other tools export (sub-system, suppressUnitConversion, a parameter
  mapping) runs in cosim, and what cosim does not support is refused with element and line.
"""
import tomllib
import zipfile

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.ssp.simulation import simulate_ssp
from fmpy.ssp.ssd import read_ssd, read_ssv

from conftest import FMU_DIR, ROOT
from test_cosim import read_csv, run_cosim

DATA = ROOT / "tests" / "data"

SSP = FMU_DIR / "ArmPrc.ssp"
STEP = 0.05


@pytest.fixture(scope="session")
def ssp():
    if not SSP.exists():
        pytest.fail(f"{SSP} is missing: run `cargo run --release -- package` first (tests/run.sh does)")
    return SSP


def test_the_package_validates_against_the_ssp_schemas(ssp):
    with zipfile.ZipFile(ssp) as z:
        names = sorted(z.namelist())
    assert names == ["SystemStructure.ssd", "resources/ArmPlant.fmu", "resources/PrcController.fmu",
                     "resources/Table1.ssv", "resources/robust.ssv"]
    ssd = read_ssd(str(ssp), validate=True)      # raises with the schema's messages
    assert ssd.version == "1.0" and ssd.name == "ArmPrc"
    comps = {c.name: c for c in ssd.system.elements}
    assert {n: c.source for n, c in comps.items()} == {
        "ArmPlant": "resources/ArmPlant.fmu", "PrcController": "resources/PrcController.fmu"}
    conns = {(c.startElement, c.startConnector, c.endElement, c.endConnector) for c in ssd.system.connections}
    assert conns == {("ArmPlant", "y1", "PrcController", "y1"), ("ArmPlant", "y2", "PrcController", "y2"),
                     ("PrcController", "u1", "ArmPlant", "u1"), ("PrcController", "u2", "ArmPlant", "u2")}
    # Every connector is a variable of its FMU with the matching causality.
    for name, comp in comps.items():
        md = read_model_description(str(FMU_DIR / f"{name}.fmu"))
        causality = {v.name: v.causality for v in md.modelVariables}
        for k in comp.connectors:
            assert causality[k.name] == k.kind, (name, k.name)
    [binding] = ssd.system.parameterBindings
    assert binding.source == "resources/Table1.ssv"
    for res in ("resources/Table1.ssv", "resources/robust.ssv"):
        read_ssv(str(ssp), resource=res, validate=True)
    with zipfile.ZipFile(ssp) as z:
        text = z.read("SystemStructure.ssd").decode()
    assert '<ssd:DefaultExperiment startTime="0.0" stopTime="60.0"/>' in text


def set_values(ssp, resource):
    ps = read_ssv(str(ssp), resource=resource)
    return {p.name: (p.type, p.value) for p in ps.parameters}


def test_the_parameter_sets_are_table1_and_the_robust_system_file(ssp):
    md = read_model_description(str(FMU_DIR / "PrcController.fmu"))
    start = {v.name: (v.type, v.start) for v in md.modelVariables}
    table1 = set_values(ssp, "resources/Table1.ssv")
    assert len(table1) >= 10
    for name, (ty, value) in table1.items():
        comp, var = name.split(".")
        assert comp == "PrcController"
        assert start[var][0] == ty
        assert float(value) == float(start[var][1]), name
    # The paper's Table 1, independently of the FMU.
    table = {k: float(v) for k, (_, v) in table1.items()}
    for var, want in {"Ts": 0.05, "Np": 20, "Nc": 6, "rc": 0.1, "rob": 1e4, "period": 20, "harmonics": 2,
                      "internal_model": 0, "observer_weighting": 0}.items():
        assert table[f"PrcController.{var}"] == want, var
    robust = set_values(ssp, "resources/robust.ssv")
    system = tomllib.loads((ROOT / "systems" / "robust.toml").read_text())
    [ctrl] = [c for c in system["components"] if c["name"] == "PrcController"]
    num = lambda v: 1.0 if v in ("true", True) else 0.0 if v in ("false", False) else float(v)
    want = {k: num(v) for k, (_, v) in table1.items()}
    want.update({f"PrcController.{k}": num(v) for k, v in ctrl["parameters"].items()})
    assert {k: num(v) for k, (_, v) in robust.items()} == want
    # Booleans: only `true` is written (fmpy's SSP master reads any Boolean text as true).
    assert robust["PrcController.start_periodic"] == ("Boolean", "true")
    assert want["PrcController.harmonics"] == 40 and want["PrcController.internal_model"] == 1


def test_cosim_runs_the_ssp_like_the_default_system_file(ssp, tmp_path):
    run_cosim("run", ssp, "--out", tmp_path / "ssp", check=0)
    run_cosim("run", ROOT / "systems" / "arm_prc.toml", "--out", tmp_path / "toml", "--plot", "none", check=0)
    a = (tmp_path / "ssp.csv").read_text()
    b = (tmp_path / "toml.csv").read_text()
    assert a == b                   # same header, same rows, every number's text identical
    assert len(a.splitlines()) == 1202


def test_the_robust_parameter_set_is_systems_robust_toml(ssp, tmp_path):
    run_cosim("run", ssp, "--parameter-set", "robust", "--stop-time", "20", "--plot", "none",
              "--out", tmp_path / "ssp", check=0)
    run_cosim("run", ROOT / "systems" / "robust.toml", "--stop-time", "20", "--plot", "none",
              "--out", tmp_path / "toml", check=0)
    a, b = read_csv(tmp_path / "ssp.csv"), read_csv(tmp_path / "toml.csv")
    assert len(b["time"]) == 401
    for name in b:
        assert np.array_equal(a[name], b[name]), name
    # --set applies on top of the set; a set that does not exist is named with those that do.
    run_cosim("run", ssp, "--parameter-set", "robust", "--set", "PrcController.rob=1e4", "--stop-time", "20",
              "--plot", "none", "--out", tmp_path / "rob", check=0)
    assert not np.array_equal(read_csv(tmp_path / "rob.csv")["PrcController.u1"], a["PrcController.u1"])
    p = run_cosim("run", ssp, "--parameter-set", "fast", check=2)
    assert "--parameter-set fast: no parameter set of that name" in p.stderr
    assert "Table1 (resources/Table1.ssv), robust (resources/robust.ssv)" in p.stderr


# --- fmpy's SSP master -----------------------------------------------------------------

@pytest.fixture(scope="session")
def fmpy_rows(ssp):
    table1 = read_ssd(str(ssp)).system.parameterBindings[0].parameterValues[0]
    return simulate_ssp(str(ssp), stop_time=60.0, step_size=STEP, parameter_set=table1)


def test_fmpy_simulate_ssp_runs_it_to_the_stop_time(fmpy_rows):
    rows = fmpy_rows
    # fmpy accumulates t += h and steps while t < stop: 1200 accumulated steps end just
    # below 60 s (rounding), so it takes a 1201st step, to about 60.05 s.
    t, times = 0.0, []
    while t < 60.0:
        times.append(t)
        t += STEP
    assert len(rows) == len(times) == 1201
    assert np.array_equal(rows["time"], times)
    assert rows["time"][-1] < 60.0 < rows["time"][-1] + STEP
    for name in ("ArmPlant.y1", "ArmPlant.y2", "PrcController.u1", "PrcController.r1", "PrcController.qp_status"):
        assert name in rows.dtype.names
    assert np.all(np.isfinite(rows["ArmPlant.y1"]))
    # Connector values are copied after the step: the controller's input is the plant's output.
    assert np.array_equal(rows["PrcController.y1"], rows["ArmPlant.y1"])
    assert np.array_equal(rows["ArmPlant.u2"], rows["PrcController.u2"])


def test_fmpy_ssp_master_started_at_zero_is_cosim_replayed_one_point_later(fmpy_rows, tmp_path):
    """fmpy's row k (stamped t_k) holds the values after the step from t_k: cosim's point
    t_(k+1). Its first step feeds both FMUs 0.0 (not y_start and u*), and the FMUs then
    see the connected outputs one step later. cosim replays each FMU alone, driven by a
    CSV of exactly the inputs fmpy's master set, and must give fmpy's rows bit for bit."""
    rows = fmpy_rows
    n = 1200                        # cosim's steps to 60 s; fmpy's extra step is not compared

    def replay(fmu, inputs, outputs, name):
        # Input at t_0 is the connectors' 0.0; at t_k (k >= 1) the value fmpy copied after step k-1.
        with open(tmp_path / f"{name}.csv", "w") as f:
            f.write("time," + ",".join(inputs) + "\n")
            for k in range(n + 1):
                vals = [0.0 if k == 0 else rows[src][k - 1] for src in inputs.values()]
                f.write(",".join(repr(float(x)) for x in [k * STEP, *vals]) + "\n")
        p = run_cosim("run", FMU_DIR / fmu, "--input-file", tmp_path / f"{name}.csv", "--stop-time", "60",
                      "--step", STEP, "--output-file", tmp_path / f"{name}_out.csv", check=0)
        assert "1201 rows" in p.stdout, p.stdout
        return read_csv(tmp_path / f"{name}_out.csv")

    plant = replay("ArmPlant.fmu", {"u1": "PrcController.u1", "u2": "PrcController.u2"}, ["y1", "y2"], "plant")
    ctrl = replay("PrcController.fmu", {"y1": "ArmPlant.y1", "y2": "ArmPlant.y2"},
                  ["u1", "u2", "r1", "r2", "mu1", "mu2", "qp_status"], "ctrl")
    for var in ("y1", "y2"):
        assert np.array_equal(plant[var][1:], rows[f"ArmPlant.{var}"][:n]), var
    for var in ("u1", "u2", "r1", "r2", "mu1", "mu2", "qp_status"):
        assert np.array_equal(ctrl[var][1:], rows[f"PrcController.{var}"][:n]), var
    # The zero start is a real kick: from rest the controller's first move is far from u*.
    assert abs(rows["PrcController.u1"][0] - rows["PrcController.r1"][0]) > 100
    # ... which the loop forgets: by the third period it tracks like cosim's run (0.1843).
    e_fmpy = rows["ArmPlant.y1"][800:1200] - rows["PrcController.r1"][800:1200]
    assert np.sqrt(np.mean(e_fmpy ** 2)) == pytest.approx(0.1843, abs=2e-3)


# --- an SSP as other tools write it ------------------------------------------------------

# An SSD as a modelling tool exports it, its parameter set and a mapping
# (rob = 2e4 * x + 0 with x = 5: 1e5).
FOREIGN_SSD = (DATA / "foreign.ssd").read_text()
TUNING_SSV = (DATA / "tuning.ssv").read_text()
TUNING_SSM = (DATA / "tuning.ssm").read_text()


def foreign_ssp(path, ssd):
    with zipfile.ZipFile(path, "w") as z:
        z.writestr("SystemStructure.ssd", ssd)
        z.writestr("resources/tuning.ssv", TUNING_SSV)
        z.writestr("resources/tuning.ssm", TUNING_SSM)
        z.write(FMU_DIR / "ArmPlant.fmu", "resources/0001_ArmPlant.fmu")
        z.write(FMU_DIR / "PrcController.fmu", "resources/0002_PrcController.fmu")
    return path


def test_a_foreign_style_ssp_runs_in_cosim(tmp_path):
    # y1 leaves the loop sub-system, passes through the "sensor" system and comes back in.
    ssd = FOREIGN_SSD.replace(
        '<ssd:Connector name="angle1" kind="output"><ssc:Real/></ssd:Connector>',
        '<ssd:Connector name="angle1" kind="output"><ssc:Real/></ssd:Connector>\n'
        '          <ssd:Connector name="angle1_in" kind="input"><ssc:Real/></ssd:Connector>').replace(
        '</ssd:Connections>\n      </ssd:System>\n      <ssd:System name="sensor">',
        '  <ssd:Connection startConnector="angle1_in" endElement="PrcController" endConnector="y1"/>\n'
        '        </ssd:Connections>\n      </ssd:System>\n      <ssd:System name="sensor">', 1)
    path = foreign_ssp(tmp_path / "exported.ssp", ssd)
    read_ssd(str(path), validate=True)          # a valid SSP 1.0
    run_cosim("run", path, "--plot", "none", "--out", tmp_path / "foreign", check=0)
    run_cosim("run", ROOT / "systems" / "arm_prc.toml", "--set", "PrcController.rob=1e5", "--stop-time", "20",
              "--plot", "none", "--out", tmp_path / "ref", check=0)
    a, b = read_csv(tmp_path / "foreign.csv"), read_csv(tmp_path / "ref.csv")
    assert len(a["time"]) == 401
    for name in b:
        assert np.array_equal(a[name], b[name]), name
    # rob = 1e5 really changed the run (against Table 1's 1e4).
    run_cosim("run", ROOT / "systems" / "arm_prc.toml", "--stop-time", "20", "--plot", "none",
              "--out", tmp_path / "t1", check=0)
    assert not np.array_equal(read_csv(tmp_path / "t1.csv")["PrcController.u1"], a["PrcController.u1"])


def test_what_cosim_does_not_run_is_refused_with_element_and_line(tmp_path):
    # The loop as exported: PrcController.y1 is connected to nothing (angle1_in is missing).
    path = foreign_ssp(tmp_path / "open.ssp", FOREIGN_SSD)
    p = run_cosim("run", path, check=2)
    assert ('SystemStructure.ssd:56: <ssd:Connection>: system "arm_loop" has no connector named '
            '"angle1_in" (connectors: angle1)') in p.stderr, p.stderr
    ssd = FOREIGN_SSD.replace(
        '<ssd:Connection startElement="PrcController" startConnector="u2" endElement="ArmPlant" endConnector="u2"/>',
        '<ssd:Connection startElement="PrcController" startConnector="u2" endElement="ArmPlant" endConnector="u2">'
        '<ssc:LinearTransformation factor="0.5"/></ssd:Connection>')
    p = run_cosim("run", foreign_ssp(tmp_path / "lin.ssp", ssd), check=2)
    assert ("SystemStructure.ssd:41: <ssc:LinearTransformation>: a linear transformation (factor 0.5, offset 0) "
            "on a connection is not supported") in p.stderr, p.stderr
    ssd = FOREIGN_SSD.replace('<ssd:Elements>\n      <ssd:System name="arm_loop">',
                              '<ssd:Elements>\n      <ssd:SignalDictionaryReference name="bus" dictionary="d"/>\n'
                              '      <ssd:System name="arm_loop">')
    p = run_cosim("run", foreign_ssp(tmp_path / "dict.ssp", ssd), check=2)
    assert "SystemStructure.ssd:14: <ssd:SignalDictionaryReference>: signal dictionaries are not supported" \
        in p.stderr, p.stderr
