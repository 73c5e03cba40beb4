"""The Rust co-simulation master (target/release/cosim) against fmpy.

- `prc-fmu` (the demo): its table against the CSV, its PNG read back pixel by pixel (png_curves.py);
- the plant alone driven by a CSV signal, against fmpy.simulate_fmu on the same input;
- ArmPlant + FaultInjector in a loop, against the fmpy reference master (fmpy_master.py);
- the default arm + controller system, against fmpy_master.arm_loop (needs PrcController.fmu);
- an FMU that returns fmi2Error mid-run; `cosim info`; a system-file error on the CLI.
"""
import subprocess
import textwrap

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu

from conftest import FMU_DIR, ROOT
from fmpy_master import DEMO_RECORD, LOOP, Component, arm_loop, cosimulate
from png_curves import check_run_plot

COSIM = ROOT / "target" / "release" / "cosim"
TOOLS = ROOT / "target" / "release" / "prc-fmu"


def run_cosim(*args, cwd=None, check=None, exe=COSIM):
    """Run the general master (`cosim`), or with exe=TOOLS the project's tooling (`prc-fmu`)."""
    if not exe.exists():
        pytest.fail(f"{exe} is missing: build with `cargo build --release --workspace --bins` (tests/run.sh does)")
    p = subprocess.run([str(exe), *map(str, args)], cwd=cwd, capture_output=True, text=True, timeout=600)
    if check is not None:
        assert p.returncode == check, f"exit {p.returncode}\nstdout:\n{p.stdout}\nstderr:\n{p.stderr}"
    return p


def read_csv(path):
    with open(path) as f:
        header = f.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return {name: data[:, i] for i, name in enumerate(header)}


class Extracted:
    """An FMU file extracted for fmpy (what fmpy_master.Component expects)."""

    def __init__(self, path, tmp):
        self.path = path
        self.dir = extract(str(path), unzipdir=str(tmp))
        self.md = read_model_description(str(path))


@pytest.fixture(scope="session")
def test_fmus(tmp_path_factory):
    """ArmPlant.fmu and the FaultInjector test FMU, packaged by `prc-fmu package --test-fixtures`."""
    out = tmp_path_factory.mktemp("fmus")
    run_cosim("package", "--test-fixtures", "--out", out, cwd=ROOT, check=0, exe=TOOLS)
    return out


def assert_same(a, b, what, tol=1e-12):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    assert a.shape == b.shape, f"{what}: {a.shape} vs {b.shape}"
    err = np.max(np.abs(a - b) / np.maximum(1.0, np.abs(b))) if a.size else 0.0
    assert err <= tol, f"{what}: largest difference {err:.3e}"


# --- the plant alone, driven by a CSV signal -------------------------------------------

# Piecewise constant, jumps on communication points written as two rows at the same time
# (fmpy's convention); d1 is nonzero from the start, so both masters must set it in
# initialization mode for the plant to start at rest with it.
SIGNAL_ROWS = [
    (0.0, 0.1, 0.0, 0.02),
    (2.0, 0.1, 0.0, 0.02),
    (2.0, -0.3, 0.25, 0.02),
    (5.0, -0.3, 0.25, 0.02),
    (5.0, -0.3, 0.25, -0.1),
    (7.5, -0.3, 0.25, -0.1),
    (7.5, 0.05, -0.1, -0.1),
    (12.0, 0.05, -0.1, -0.1),
]
PLANT_PARAMS = {"y1_start": 0.0, "y2_start": 10.0, "gain1": 1.1, "dead_time": 0.012}


def test_plant_with_a_csv_signal_matches_fmpy_simulate_fmu(tmp_path):
    with open(tmp_path / "drive.csv", "w") as f:
        f.write("time,u1,u2,d1\n")
        for row in SIGNAL_ROWS:
            f.write(",".join(repr(x) for x in row) + "\n")
    (tmp_path / "plant.toml").write_text(textwrap.dedent(f"""\
        stop = 10.0
        step = 0.05
        connections = ["drive.u1 -> ArmPlant.u1", "drive.u2 -> ArmPlant.u2", "drive.d1 -> ArmPlant.d1"]
        record = ["ArmPlant.y1", "ArmPlant.y2", "ArmPlant.u1"]
        [[components]]
        name = "ArmPlant"
        fmu = "{FMU_DIR / 'ArmPlant.fmu'}"
        parameters = {{ y1_start = 0.0, y2_start = 10.0, gain1 = 1.1, dead_time = 0.012 }}
        [[signals]]
        name = "drive"
        file = "drive.csv"
        """))
    run_cosim("run", tmp_path / "plant.toml", "--out", tmp_path / "out" / "plant", check=0)
    ours = read_csv(tmp_path / "out" / "plant.csv")

    signal = np.array(SIGNAL_ROWS, dtype=[("time", float), ("u1", float), ("u2", float), ("d1", float)])
    ref = simulate_fmu(str(FMU_DIR / "ArmPlant.fmu"), start_time=0.0, stop_time=10.0, output_interval=0.05,
                       input=signal, start_values=PLANT_PARAMS, output=["y1", "y2", "u1"])
    assert len(ref) == 201 and len(ours["time"]) == 201
    assert_same(ours["time"], ref["time"], "time")
    for v in ("y1", "y2"):
        assert_same(ours[f"ArmPlant.{v}"], ref[v], v)
    # Recorded inputs: cosim records after the exchange at t_k (the value held over
    # [t_k, t_k+h]); fmpy samples after the step to t_k, before setting the next input
    # (the value held over [t_k-h, t_k]). Same signal, shifted by one row.
    assert_same(ours["ArmPlant.u1"][:-1], ref["u1"][1:], "u1")
    assert ours["ArmPlant.u1"][40] == -0.3 and ours["ArmPlant.u1"][39] == 0.1
    # The inputs really change the output (a comparison of two constants proves nothing).
    assert np.ptp(ours["ArmPlant.y1"]) > 0.1 and np.ptp(ours["ArmPlant.y2"]) > 0.1


# --- the Rust master and the fmpy master on the same system ------------------------------

def test_rust_and_fmpy_masters_agree_on_a_plant_loop(test_fmus, tmp_path):
    """ArmPlant with a unit delay (FaultInjector) in a feedback loop, and gains/dead time."""
    (tmp_path / "loop.toml").write_text(textwrap.dedent(f"""\
        stop = 20.0
        step = 0.05
        connections = ["ArmPlant.y1 -> F.u", "F.y -> ArmPlant.u2", "ArmPlant.y2 -> G.u", "G.y -> ArmPlant.u1"]
        record = ["ArmPlant.y1", "ArmPlant.y2", "F.y", "G.y", "F.steps"]
        [[components]]
        name = "ArmPlant"
        fmu = "{test_fmus / 'ArmPlant.fmu'}"
        parameters = {{ gain2 = 0.9, dead_time = 0.03, y1_start = 1.0, y2_start = -2.0 }}
        [[components]]
        name = "F"
        fmu = "{test_fmus / 'FaultInjector.fmu'}"
        [[components]]
        name = "G"
        fmu = "{test_fmus / 'FaultInjector.fmu'}"
        """))
    run_cosim("run", tmp_path / "loop.toml", "--out", tmp_path / "loop", check=0)
    ours = read_csv(tmp_path / "loop.csv")

    plant = Extracted(test_fmus / "ArmPlant.fmu", tmp_path / "p")
    fault = Extracted(test_fmus / "FaultInjector.fmu", tmp_path / "f")
    record = ["ArmPlant.y1", "ArmPlant.y2", "F.y", "G.y", "F.steps"]
    ref = cosimulate(
        [Component("ArmPlant", plant, {"gain2": 0.9, "dead_time": 0.03, "y1_start": 1.0, "y2_start": -2.0}),
         Component("F", fault), Component("G", fault)],
        [("ArmPlant.y1", "F.u"), ("F.y", "ArmPlant.u2"), ("ArmPlant.y2", "G.u"), ("G.y", "ArmPlant.u1")],
        step=0.05, stop=20.0, record=record)
    assert_same(ours["time"], ref["time"], "time", tol=0.0)
    for name in record:
        assert_same(ours[name], ref[name], name)
    assert np.ptp(ours["ArmPlant.y1"]) > 0.1


def test_default_system_matches_the_fmpy_master(plant_fmu, controller_fmu, tmp_path):
    run_cosim("run", "--out", tmp_path / "demo", check=0, exe=TOOLS)
    ours = read_csv(tmp_path / "demo.csv")
    ref = arm_loop(plant_fmu, controller_fmu, periods=3)
    assert len(ours["time"]) == 1201
    assert_same(ours["time"], ref["time"], "time", tol=0.0)
    for name in DEMO_RECORD:
        assert_same(ours[name], ref[name], name)


def test_cargo_run_demo_writes_results_and_prints_the_table():
    """`prc-fmu` without arguments (what `cargo run --release` runs): package, run, write."""
    for f in ("demo.csv", "demo.png"):
        (ROOT / "results" / f).unlink(missing_ok=True)
    p = run_cosim(cwd=ROOT, check=0, exe=TOOLS)
    assert (ROOT / "results" / "demo.csv").stat().st_size > 0
    assert "last period (40 s – 60 s)" in p.stdout, p.stdout
    rows = {line.split()[1]: line.split() for line in p.stdout.splitlines() if line.startswith("joint ")}
    assert set(rows) == {"1", "2"}, p.stdout
    demo = read_csv(ROOT / "results" / "demo.csv")
    for name in ["ArmPlant.y1", "ArmPlant.y2", "PrcController.u1", "PrcController.u2",
                 "PrcController.r1", "PrcController.r2"]:
        assert name in demo
    # The printed RMS is that of the last 400 samples of the CSV.
    for j in (1, 2):
        e = demo[f"ArmPlant.y{j}"][-400:] - demo[f"PrcController.r{j}"][-400:]
        assert float(rows[str(j)][2]) == pytest.approx(np.sqrt(np.mean(e ** 2)), rel=1e-3, abs=1e-4)
    # The PNG shows the last period (t = 40 s ... 60 s) of the CSV: each curve's pixels are
    # where an affine map of the recorded samples puts them (png_curves reads them back).
    joints = [(f"ArmPlant.y{j}", f"PrcController.r{j}", f"PrcController.u{j}") for j in (1, 2)]
    worst = check_run_plot(ROOT / "results" / "demo.png", demo, joints, t_from=40.0)
    assert len(worst) == 6 and max(worst.values()) <= 1.0, worst
    # The check tells the joints apart: the columns swapped do not pass.
    with pytest.raises(AssertionError):
        check_run_plot(ROOT / "results" / "demo.png", demo, joints[::-1], t_from=40.0)


# --- errors ---------------------------------------------------------------------------

def test_an_fmu_error_mid_run_stops_cleanly_with_the_fmus_message(test_fmus, tmp_path):
    (tmp_path / "fault.toml").write_text(textwrap.dedent(f"""\
        stop = 5.0
        step = 0.05
        connections = ["ArmPlant.y1 -> F.u", "F.y -> ArmPlant.u1"]
        [[components]]
        name = "ArmPlant"
        fmu = "{test_fmus / 'ArmPlant.fmu'}"
        [[components]]
        name = "F"
        fmu = "{test_fmus / 'FaultInjector.fmu'}"
        parameters = {{ fail_at = 1.25 }}
        """))
    p = run_cosim("run", tmp_path / "fault.toml", "--out", tmp_path / "fault", check=1)
    assert ("error: F returned fmi2Error at t = 1.25: fmi2DoStep: step from t = 1.25 failed: "
            "injected failure: the step from t = 1.25 reaches fail_at = 1.25") in p.stderr, p.stderr
    # What was recorded until then is written.
    rec = read_csv(tmp_path / "fault.csv")
    assert len(rec["time"]) == 26 and rec["time"][-1] == 1.25
    assert list(rec) == ["time", "ArmPlant.y1", "ArmPlant.y2", "F.y", "F.steps"]
    assert "26 rows recorded until then" in p.stderr


def test_a_system_file_error_names_line_and_problem(tmp_path):
    (tmp_path / "bad.toml").write_text(textwrap.dedent(f"""\
        stop = 1.0
        step = 0.05
        connections = [
            "ArmPlant.y3 -> ArmPlant.u1",
        ]
        [[components]]
        name = "ArmPlant"
        fmu = "{FMU_DIR / 'ArmPlant.fmu'}"
        """))
    p = run_cosim("run", tmp_path / "bad.toml", check=2)
    assert "bad.toml:4:5: ArmPlant has no variable \"y3\" (outputs: y1, y2)" in p.stderr, p.stderr


def test_a_step_the_controller_cannot_take(tmp_path):
    p = run_cosim("run", "--step", "0.03", "--stop-time", "1.2", check=2, exe=TOOLS)
    assert "--step 0.03: PrcController cannot take the communication step 0.03 s" in p.stderr, p.stderr
    # With the check off, the controller itself refuses the step: fmi2Error at t = 0.
    text = (ROOT / "systems" / "arm_prc.toml").read_text()
    text = text.replace('fmu = "../target/fmu/ArmPlant.fmu"', f'fmu = "{FMU_DIR / "ArmPlant.fmu"}"')
    text = text.replace('fmu = "../target/fmu/PrcController.fmu"', f'fmu = "{FMU_DIR / "PrcController.fmu"}"\ncheck_step = false')
    (tmp_path / "h003.toml").write_text(text)
    p = run_cosim("run", tmp_path / "h003.toml", "--step", "0.03", "--stop-time", "1.2",
                  "--out", tmp_path / "h003", check=1)
    assert "PrcController returned fmi2Error at t = 0: fmi2DoStep" in p.stderr, p.stderr


# --- cosim info -----------------------------------------------------------------------

@pytest.mark.parametrize("identifier", ["ArmPlant", "PrcController"])
def test_info_lists_every_variable(identifier):
    path = FMU_DIR / f"{identifier}.fmu"
    p = run_cosim("info", path, check=0)
    md = read_model_description(str(path))
    assert f"modelIdentifier     {identifier}" in p.stdout
    assert md.guid in p.stdout
    lines = p.stdout.splitlines()
    for v in md.modelVariables:
        assert any(line.split()[:3] == [str(v.valueReference), v.name, v.causality] for line in lines if line.strip()), \
            f"{v.name} missing in:\n{p.stdout}"
    assert f"{len(md.modelVariables)} variables:" in p.stdout
    assert "direct feedthrough: none" in p.stdout


def _has_avx():
    try:
        flags = next(l for l in open("/proc/cpuinfo") if l.startswith("flags"))
    except (OSError, StopIteration):
        return False
    return " avx " in f" {flags.split(':', 1)[1].strip()} "


@pytest.mark.parametrize("sets", [
    [],  # Table 1: companion internal model, pulse basis
    # modal internal model with the harmonic weighting, a design delay, a delayed and noisy
    # plant with a gain error (split ZOH steps), Laguerre moves
    ["PrcController.internal_model=1", "PrcController.observer_weighting=1",
     "PrcController.design_delay=2", "PrcController.laguerre_n=4", "PrcController.laguerre_a=0.5",
     "ArmPlant.dead_time=0.13", "ArmPlant.noise_std=0.1", "ArmPlant.gain1=1.2"],
], ids=["table1", "modal-delay-noise"])
def test_avx_and_portable_step_kernels_give_the_same_bits(sets, tmp_path):
    """The FMUs' step loops run compiled for AVX where the processor has it (prc/src/simd.rs)
    and for any x86-64 otherwise; PRC_FMU_PORTABLE forces the latter. Both must write the same
    CSV, byte for byte, over 200 s (4 000 steps) of the default loop."""
    import os
    if not _has_avx():
        pytest.skip("this processor has no AVX: only the portable variant can run here")
    args = ["run", ROOT / "systems" / "arm_prc.toml", "--stop-time", "200", "--plot", "none"]
    for s in sets:
        args += ["--set", s]
    outs = {}
    for name, env in [("avx", {}), ("portable", {"PRC_FMU_PORTABLE": "1"})]:
        out = tmp_path / name
        p = subprocess.run([str(COSIM), *map(str, args), "--out", str(out)], capture_output=True,
                           text=True, timeout=600, env={**os.environ, **env})
        assert p.returncode == 0, p.stderr
        outs[name] = (out.with_suffix(".csv")).read_bytes()
    assert len(outs["avx"]) > 4000 * 50
    assert outs["avx"] == outs["portable"]
