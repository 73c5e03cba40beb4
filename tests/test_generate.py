"""`prc-fmu generate` on the user's own plants (issue 13): the generated Arm pair has the
shipped tables and reproduces the demo; a SISO servo, a 3×3 coupled plant, a 2×3 wide
plant and a state-space model, each generated with a reference of exactly K = 2
harmonics, track it to below 1e-6 of its amplitude in an fmpy loop, while scipy's exact
ZOH of the same model file, fed the recorded inputs, reproduces the plant FMU's outputs.
"""
import contextlib
import csv
import subprocess
import tomllib

import numpy as np
import pytest
import scipy.linalg
import scipy.signal
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from conftest import ROOT, Unpacked, fmu_path
from fmpy_master import Component, cosimulate

PRC_FMU = ROOT / "target" / "release" / "prc-fmu"
TS = 0.05
PERIOD = 4.0
PERIODS = 20


def generate(model, name, out, reference=None):
    if not PRC_FMU.exists():
        pytest.fail(f"{PRC_FMU} is missing: run `cargo build --release` first (tests/run.sh does)")
    cmd = [str(PRC_FMU), "generate", "--model", str(model), "--name", name, "--out", str(out)]
    if reference is not None:
        cmd += ["--reference", str(reference)]
    return subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)


def harmonic_reference(p, n=int(round(PERIOD / TS))):
    """One period of p references of exactly K = 2 harmonics (and a constant)."""
    t = np.arange(n) * TS
    w = 2 * np.pi / PERIOD
    return t, [0.5 * (i + 1) + np.cos(w * t + 0.3 * i) + 0.4 * np.sin(2 * w * t + 0.7 * i) for i in range(p)]


def write_reference(path, p):
    t, cols = harmonic_reference(p)
    with open(path, "w") as f:
        f.write("time," + ",".join(f"y{i + 1}" for i in range(p)) + "\n")
        for k in range(len(t)):
            f.write(",".join(repr(float(x)) for x in [t[k]] + [c[k] for c in cols]) + "\n")


def continuous_model(path):
    """(A, B, C) of a model file, built here from the file alone: the [ss] block as
    written, or every element b(s)/a(s) through scipy's tf2ss, stacked."""
    doc = tomllib.loads(path.read_text())
    p, m = len(doc["outputs"]), len(doc["inputs"])
    if "ss" in doc:
        ss = doc["ss"]
        return (np.array(ss["a"], float), np.array(ss["b"], float), np.array(ss["c"], float))
    blocks = []
    for i in range(p):
        for j in range(m):
            g = doc[f"G{i + 1}{j + 1}"]
            if not any(g["num"]):
                continue  # a zero element adds nothing
            a, b, c, d = scipy.signal.tf2ss(g["num"], g["den"])
            assert np.all(d == 0)
            blocks.append((i, j, a, b, c))
    n = sum(blk[2].shape[0] for blk in blocks)
    A, B, C = np.zeros((n, n)), np.zeros((n, m)), np.zeros((p, n))
    off = 0
    for i, j, a, b, c in blocks:
        k = a.shape[0]
        A[off:off + k, off:off + k] = a
        B[off:off + k, j] = b[:, 0]
        C[i, off:off + k] = c[0]
        off += k
    return A, B, C


def zoh_outputs(path, u):
    """y(k) of the model at rest under u(0) before t = 0, u(k) held over each step: the
    exact ZOH (scipy's cont2discrete), independent of the FMU's realization."""
    A, B, C = continuous_model(path)
    ad, bd, *_ = scipy.signal.cont2discrete((A, B, C, np.zeros((C.shape[0], B.shape[1]))), TS, "zoh")
    x = np.linalg.solve(np.eye(len(A)) - ad, bd @ u[0])
    ys = []
    for uk in u:
        ys.append(C @ x)
        x = ad @ x + bd @ uk
    return np.array(ys)


CASES = {
    # name: (model file, outputs, inputs)
    "servo": ("servo.toml", 1, 1),
    "coupled3": ("coupled3.toml", 3, 3),
    "wide2x3": ("wide2x3.toml", 2, 3),
    "two_mass_ss": ("two_mass_ss.toml", 2, 2),
}


@pytest.fixture(scope="module")
def generated(tmp_path_factory):
    """{case: (plant, controller)}, each generated and unpacked (removed after the module's
    tests, also when generating a later case fails)."""
    out = tmp_path_factory.mktemp("generated")
    made = {}
    with contextlib.ExitStack() as unpacked:
        for name, (model, p, _) in CASES.items():
            ref = out / f"{name}_period.csv"
            write_reference(ref, p)
            r = generate(ROOT / "models" / "examples" / model, f"G{name}", out, ref)
            assert r.returncode == 0, r.stderr
            made[name] = tuple(unpacked.enter_context(Unpacked(out / f"G{name}{kind}.fmu"))
                               for kind in ("Plant", "Controller"))
        yield made


@pytest.mark.parametrize("name", list(CASES))
def test_generated_loop_tracks_k_harmonics_and_the_plant_is_the_exact_zoh(generated, name):
    model, p, m = CASES[name]
    plant, ctrl = generated[name]
    pn, cn = plant.md.coSimulation.modelIdentifier, ctrl.md.coSimulation.modelIdentifier
    links = [(f"{pn}.y{i}", f"{cn}.y{i}") for i in range(1, p + 1)]
    links += [(f"{cn}.u{j}", f"{pn}.u{j}") for j in range(1, m + 1)]
    record = [f"{pn}.y{i}" for i in range(1, p + 1)] + [f"{cn}.r{i}" for i in range(1, p + 1)]
    record += [f"{cn}.u{j}" for j in range(1, m + 1)]
    res = cosimulate([Component(pn, plant), Component(cn, ctrl)], links, step=TS,
                     stop=PERIOD * PERIODS, record=record)
    n = int(round(PERIOD / TS))
    last = slice(-n - 1, -1)  # the last whole period, k = (PERIODS - 1)·n … PERIODS·n − 1
    _, ref = harmonic_reference(p)
    for i in range(1, p + 1):
        amplitude = (ref[i - 1].max() - ref[i - 1].min()) / 2
        e = res[f"{pn}.y{i}"][last] - res[f"{cn}.r{i}"][last]
        assert np.abs(e).max() < 1e-6 * amplitude, f"{name} y{i}: last-period max |e| = {np.abs(e).max():.3e}"
        # The controller's reference is the file's period, repeated.
        np.testing.assert_allclose(res[f"{cn}.r{i}"][last], ref[i - 1], rtol=0, atol=1e-12)
    u = np.column_stack([res[f"{cn}.u{j}"] for j in range(1, m + 1)])
    y = np.column_stack([res[f"{pn}.y{i}"] for i in range(1, p + 1)])
    y_zoh = zoh_outputs(ROOT / "models" / "examples" / model, u)
    scale = np.abs(y).max()
    assert np.abs(y - y_zoh).max() < 1e-8 * scale, f"{name}: plant FMU vs scipy ZOH {np.abs(y - y_zoh).max():.3e}"


@pytest.mark.parametrize("name", ["servo", "wide2x3", "two_mass_ss"])
def test_generated_fmus_pass_fmpy_validate(generated, name):
    for fmu in generated[name]:
        assert validate_fmu(str(fmu.path)) == []


def _table(md):
    return [(v.name, v.type, v.causality, v.variability, v.valueReference, v.start)
            for v in md.modelVariables]


def _read_csv(path):
    with open(path) as f:
        rows = list(csv.reader(f))
    head = [h.split(".", 1)[-1] for h in rows[0]]
    return head, np.array([[float(x) for x in r] for r in rows[1:]])


def test_generated_arm_has_the_shipped_tables_and_reproduces_the_demo(tmp_path):
    r = generate(ROOT / "models" / "arm.toml", "Arm", tmp_path, ROOT / "models" / "arm_period.csv")
    assert r.returncode == 0, r.stderr
    for shipped, made in [("ArmPlant", "ArmPlant"), ("PrcController", "ArmController")]:
        ours = read_model_description(str(tmp_path / f"{made}.fmu"))
        theirs = read_model_description(str(fmu_path(shipped)))
        assert _table(ours) == _table(theirs), made
        # `--name Arm` makes the plant's identifier ArmPlant too: then it is the shipped FMU.
        assert (ours.guid == theirs.guid) == (made == shipped)
    demo = subprocess.run([str(PRC_FMU), "run", "--out", str(tmp_path / "demo"), "--plot", "none"],
                          cwd=ROOT, capture_output=True, text=True)
    assert demo.returncode == 0, demo.stderr
    gen = subprocess.run([str(PRC_FMU), "run", str(tmp_path / "Arm.ssp"), "--out", str(tmp_path / "arm"),
                          "--plot", "none"], cwd=ROOT, capture_output=True, text=True)
    assert gen.returncode == 0, gen.stderr
    h1, d1 = _read_csv(tmp_path / "demo.csv")
    h2, d2 = _read_csv(tmp_path / "arm.csv")
    assert h1 == h2 and d1.shape == d2.shape == (1201, 10)
    assert np.abs(d1 - d2).max() <= 1e-12


def test_tall_and_malformed_models_are_refused_naming_why(tmp_path):
    tall = tmp_path / "tall.toml"
    tall.write_text('inputs = ["u"]\noutputs = ["y1", "y2"]\n[G11]\nnum = [1]\nden = [1, 1]\n'
                    '[G21]\nnum = [1]\nden = [1, 2]\n')
    r = generate(tall, "Tall", tmp_path)
    assert r.returncode != 0 and "tall" in r.stderr and "2 outputs but only 1 inputs" in r.stderr
    bad = tmp_path / "bad.toml"
    bad.write_text('inputs = ["u"]\noutputs = ["y"]\n[ss]\na = [[-1]]\nb = [[1]]\nc = [[1]]\nd = [[0.5]]\n')
    r = generate(bad, "Bad", tmp_path)
    assert r.returncode != 0 and "ss.d[0][0]" in r.stderr and "direct feedthrough" in r.stderr
    assert not (tmp_path / "BadPlant.fmu").exists()


def _instantiate(unpacked, name):
    """An fmpy instance with a recorder of its log messages (`.log.text()`)."""
    from fmpy.fmi2 import FMU2Slave
    from fmu_helpers import LogRecorder
    md = unpacked.md
    slave = FMU2Slave(guid=md.guid, unzipDirectory=unpacked.dir,
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
    slave.log = LogRecorder()  # kept alive by fmu_helpers (fmpy's logger proxy)
    try:
        slave.instantiate(callbacks=slave.log.callbacks)
    except Exception as e:
        raise RuntimeError(slave.log.text()) from e
    return slave


def test_a_generated_fmu_refuses_resources_that_do_not_match_its_model_description(generated, tmp_path):
    import shutil
    plant, _ = generated["coupled3"]
    for change in ["manifest removed", "another model"]:
        copy = tmp_path / change.replace(" ", "_")
        shutil.copytree(plant.dir, copy)
        res = copy / "resources"
        if change == "manifest removed":
            (res / "generated.toml").unlink()
        else:
            shutil.copy(ROOT / "models" / "examples" / "servo.toml", res / "coupled3.toml")
        fake = type("U", (), {"dir": str(copy), "md": plant.md})()
        with pytest.raises(RuntimeError, match="does not match this binary's GUID|one column per output"):
            _instantiate(fake, "mismatch")


def test_generated_fmu_state_serialized_mid_run_reproduces_the_continuation(generated):
    plant, ctrl = generated["wide2x3"]
    pn, cn = plant.md.coSimulation.modelIdentifier, ctrl.md.coSimulation.modelIdentifier
    u_vr = [ctrl.var[f"u{j}"].valueReference for j in (1, 2, 3)]
    y_vr = [plant.var[f"y{i}"].valueReference for i in (1, 2)]

    def start():
        p, c = _instantiate(plant, pn), _instantiate(ctrl, cn)
        for s in (p, c):
            s.setupExperiment(startTime=0.0)
            s.enterInitializationMode()
            s.exitInitializationMode()
        return p, c

    def run(p, c, k0, k1):
        ys = []
        for k in range(k0, k1):
            u, y = c.getReal(u_vr), p.getReal(y_vr)
            p.setReal([plant.var[f"u{j}"].valueReference for j in (1, 2, 3)], u)
            c.setReal([ctrl.var[f"y{i}"].valueReference for i in (1, 2)], y)
            ys.append(y)
            for s in (p, c):
                s.doStep(currentCommunicationPoint=k * TS, communicationStepSize=TS)
        return ys

    p, c = start()
    run(p, c, 0, 100)
    saved = [s.serializeFMUstate(s.getFMUstate()) for s in (p, c)]
    expected = run(p, c, 100, 200)
    for s in (p, c):
        s.terminate()
        s.freeInstance()
    p2, c2 = start()
    for s, blob in zip((p2, c2), saved):
        s.setFMUstate(s.deSerializeFMUstate(blob))
    assert run(p2, c2, 100, 200) == expected
    for s in (p2, c2):
        s.terminate()
        s.freeInstance()
