"""The study at the FMU level: the key facts through the two FMUs in the fmpy
reference master (tests/fmpy_master.py, independent of the Rust master), the Laguerre
parameters, and the `prc-fmu analyze` / `prc-fmu study` commands.

The eigenvalue side of the same facts is tested in prc/tests/analysis.rs.
"""
import shutil
import subprocess

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException

from conftest import ROOT
from fmpy_master import arm_loop
from fmu_helpers import LogRecorder, Slave, refused_at_initialization

N = 400  # samples per period
COSIM = ROOT / "target" / "release" / "prc-fmu"
# systems/robust.toml (the recommended configuration)
ROBUST = {"internal_model": 1, "harmonics": 40, "observer_weighting": 1, "weight_exponent": 0.5,
          "rob": 1e5, "start_periodic": True}


def period_rms(res, j, p):
    """RMS of e = y_j - r_j over period p (1-based: t in ((p-1)T, pT])."""
    e = res[f"ArmPlant.y{j}"] - res[f"PrcController.r{j}"]
    seg = e[(p - 1) * N + 1:p * N + 1]
    return float(np.sqrt(np.mean(seg ** 2)))


def test_robust_configuration_tracks_to_0_006_and_0_009_deg_in_period_3(plant_fmu, controller_fmu):
    res = arm_loop(plant_fmu, controller_fmu, periods=3, controller_params=ROBUST)
    assert period_rms(res, 1, 3) <= 0.006, period_rms(res, 1, 3)
    assert period_rms(res, 2, 3) <= 0.009, period_rms(res, 2, 3)


@pytest.mark.parametrize("plant_params", [
    {"gain1": 0.3, "gain2": 0.3},
    {"gain1": 3.0, "gain2": 3.0},
    {"dead_time": 0.1},
    {"freq_scale": 0.8},
    {"freq_scale": 1.2},
], ids=["gain0.3", "gain3", "deadtime0.1", "fs0.8", "fs1.2"])
def test_robust_configuration_stays_stable_under_gain_and_dead_time_errors(
        plant_fmu, controller_fmu, plant_params):
    # Spectral radius < 1 (docs/REPORT.md section 2); here: bounded and not growing
    # between periods 10 and 20.
    res = arm_loop(plant_fmu, controller_fmu, periods=20, controller_params=ROBUST,
                   plant_params=plant_params)
    for j in (1, 2):
        y = res[f"ArmPlant.y{j}"]
        assert np.all(np.isfinite(y)) and np.max(np.abs(y)) < 500
        assert period_rms(res, j, 20) <= 1.05 * period_rms(res, j, 10), (j, plant_params)


def test_rob_1e3_diverges_at_gain_0_93_while_1e4_and_1e5_stay_bounded(plant_fmu, controller_fmu):
    gain = {"gain1": 0.93, "gain2": 0.93}
    runs = {rob: arm_loop(plant_fmu, controller_fmu, periods=20, controller_params={"rob": rob},
                          plant_params=gain)
            for rob in (1e3, 1e4, 1e5)}
    r3 = runs[1e3]
    for j in (1, 2):
        assert period_rms(r3, j, 20) > 1e5 * period_rms(r3, j, 1), j
        # exponential growth at the rate of the unstable eigenvalue pair: rho^400 = 2.13
        growth = period_rms(r3, j, 20) / period_rms(r3, j, 19)
        assert 1.9 < growth < 2.4, growth
    for rob in (1e4, 1e5):
        for j in (1, 2):
            assert period_rms(runs[rob], j, 20) < 1.1, (rob, j)
            assert period_rms(runs[rob], j, 20) <= 1.001 * period_rms(runs[rob], j, 15), (rob, j)


def test_laguerre_a0_equals_the_pulse_basis_through_the_fmu(plant_fmu, controller_fmu):
    pulse = arm_loop(plant_fmu, controller_fmu, periods=2, controller_params={"Nc": 3})
    lag = arm_loop(plant_fmu, controller_fmu, periods=2,
                   controller_params={"laguerre_n": 3, "laguerre_a": 0.0, "Nc": 6})
    for name in ["ArmPlant.y1", "ArmPlant.y2", "PrcController.u1", "PrcController.u2"]:
        np.testing.assert_allclose(lag[name], pulse[name], rtol=0, atol=1e-12, err_msg=name)
    other = arm_loop(plant_fmu, controller_fmu, periods=2,
                     controller_params={"laguerre_n": 3, "laguerre_a": 0.8})
    assert np.max(np.abs(other["PrcController.u1"] - pulse["PrcController.u1"])) > 1e-3
    for j in (1, 2):
        assert period_rms(other, j, 2) < 0.3


@pytest.mark.parametrize("params, needle", [
    ({"laguerre_n": 0, "laguerre_a": 0.5}, "laguerre_a"),
    ({"laguerre_n": 3, "laguerre_a": 1.0}, "laguerre_a"),
    ({"laguerre_n": 2, "laguerre_a": -0.1}, "laguerre_a"),
])
def test_bad_laguerre_parameters_are_rejected_at_initialization(controller_fmu, params, needle):
    errors, log = refused_at_initialization(controller_fmu, params)
    assert errors and needle in errors[-1], log


def test_negative_laguerre_n_is_refused_when_set(controller_fmu):
    rec = LogRecorder()
    s = Slave(controller_fmu, "bad", logger=rec.callbacks)
    with pytest.raises(FMICallException):
        s.set(laguerre_n=-1)
    assert "laguerre_n" in rec.text()
    s.fmu.freeInstance()


def run_cosim(*args, check=0):
    if not COSIM.exists():
        pytest.fail(f"{COSIM} is missing: build with `cargo build --release` (tests/run.sh does)")
    p = subprocess.run([str(COSIM), *map(str, args)], cwd=ROOT, capture_output=True, text=True,
                       timeout=600)
    assert p.returncode == check, f"exit {p.returncode}\nstdout:\n{p.stdout}\nstderr:\n{p.stderr}"
    return p


def test_cosim_analyze_reports_the_unstable_perturbed_loop(tmp_path):
    out = run_cosim("analyze", "--set", "PrcController.rob=1e3", "--plant", "gain=0.93",
                    "--no-margins", "--out", tmp_path).stdout
    assert "spectral radius 1.0018" in out and "UNSTABLE" in out, out
    out = run_cosim("analyze", "--set", "internal_model=1", "--set", "harmonics=40",
                    "--set", "observer_weighting=1", "--out", tmp_path).stdout
    assert "(stable)" in out and "input dead time             111" in out, out
    for f in ("sigma.csv", "sigma.png", "poles.png"):
        assert (tmp_path / f).stat().st_size > 1000
    bad = run_cosim("analyze", "--set", "observer_weighting=1", "--out", tmp_path, check=1)
    assert "observer_weighting" in bad.stderr


def test_cosim_study_paper_writes_figures_tables_and_report_regions(tmp_path):
    report = tmp_path / "REPORT.md"
    shutil.copy(ROOT / "docs" / "REPORT.md", report)
    out = tmp_path / "figures"
    run_cosim("study", "paper", "--no-package", "--out", out, "--report", report)
    for f in ("fig2-table1.png", "fig3-rob1e5.png", "fig4-rob1e3-gain093.png",
              "fig4-period-rms.png", "noise-rob-tradeoff.png", "study-paper.md",
              "paper-perturbed.csv"):
        assert (out / f).stat().st_size > 100, f
    text = report.read_text()
    start = text.index("<!-- study:paper-perturbed -->")
    region = text[start:text.index("<!-- /study:paper-perturbed -->")]
    assert region.count("diverges (ρ > 1)") == 1 and region.count("bounded (ρ < 1)") == 2, region
    # The committed report is what the command writes (the paper part of it).
    committed = (ROOT / "docs" / "REPORT.md").read_text()
    c_start = committed.index("<!-- study:paper-perturbed -->")
    assert committed[c_start:committed.index("<!-- /study:paper-perturbed -->")] == region
