"""examples/*.py: each example's main(out_dir) runs, and what it returns and draws is checked
against expectations computed independently here (analytic model, cosim, documented numbers)."""
import sys

import matplotlib.image as mpimg
import numpy as np
import pytest

from conftest import ROOT
from fmu_helpers import step_response
from test_cosim import read_csv, run_cosim

sys.path.insert(0, str(ROOT / "examples"))

import closed_loop_fmpy  # noqa: E402
import closed_loop_ssp  # noqa: E402
import constrained  # noqa: E402
import parallel_study  # noqa: E402
import plant_step  # noqa: E402
import rob_sweep  # noqa: E402
import robust_vs_table1  # noqa: E402

# matplotlib's default cycle colours the examples draw their curves in
BLUE, ORANGE, GREEN, RED = (0x1F, 0x77, 0xB4), (0xFF, 0x7F, 0x0E), (0x2C, 0xA0, 0x2C), (0xD6, 0x27, 0x28)


def check_png(path, size, colours):
    """A real PNG of `size` (w, h) pixels, not all background, with every curve colour drawn."""
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    img = mpimg.imread(path)
    assert img.shape[:2] == (size[1], size[0])
    rgb = np.round(img[..., :3] * 255).astype(int)
    assert np.mean(np.all(rgb == 255, axis=-1)) < 0.99, "nothing drawn"
    for c in colours:
        n = np.sum(np.all(np.abs(rgb - np.array(c)) <= 2, axis=-1))
        assert n > 50, f"colour {c} appears at {n} pixels only"


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    """The reference: `cosim run systems/arm_prc.toml` (Table 1, 60 s)."""
    out = tmp_path_factory.mktemp("demo") / "demo"
    run_cosim("run", ROOT / "systems" / "arm_prc.toml", "--out", out, "--plot", "none", check=0)
    return read_csv(f"{out}.csv")


def rms(x):
    return float(np.sqrt(np.mean(np.asarray(x) ** 2)))


def test_plant_step_matches_the_analytic_response(tmp_path):
    r = plant_step.main(tmp_path)
    t = r["time"]
    assert len(t) == 401 and t[-1] == pytest.approx(20.0)
    # the FMU and the example's scipy.signal response, each against the partial fractions of fmu_helpers
    for key, i in (("y1", 0), ("y2", 1)):
        exact = step_response(i, 0, t)
        np.testing.assert_allclose(r[key], exact, rtol=0, atol=1e-6)
        np.testing.assert_allclose(r[f"{key}_analytic"], exact, rtol=0, atol=1e-6)
    assert r["max_error"] < 1e-6
    assert r["y1"][-1] == pytest.approx(1.0, abs=1e-3)          # G11(0) = 1
    check_png(r["png"], (800, 450), [BLUE, ORANGE])


def test_closed_loop_fmpy_master_is_cosim(tmp_path, demo):
    r = closed_loop_fmpy.main(tmp_path)
    np.testing.assert_array_equal(r["time"], demo["time"])
    # same semantics, same FMUs: bit for bit
    for name in ("ArmPlant.y1", "ArmPlant.y2", "PrcController.u1", "PrcController.u2", "PrcController.r1"):
        np.testing.assert_array_equal(r[name], demo[name], err_msg=name)
    # the documented last-period RMS of Table 1 (docs/REPORT.md: 0.1843 / 0.2856 deg)
    assert r["rms_last_period"] == pytest.approx((0.1843, 0.2856), abs=5e-4)
    check_png(r["png"], (800, 450), [BLUE, ORANGE])


def test_closed_loop_ssp_agrees_with_cosim_in_the_last_period(tmp_path, demo):
    r = closed_loop_ssp.main(tmp_path)
    rows = r["rows"]
    assert len(rows) == 1201
    # fmpy's row k holds cosim's point t_(k+1): its time + h is cosim's time
    np.testing.assert_allclose(r["time"][:1200], demo["time"][1:], rtol=0, atol=1e-9)
    # the reference is the same function of time at every point
    np.testing.assert_allclose(rows["PrcController.r1"][:1200], demo["PrcController.r1"][1:], rtol=0, atol=1e-9)
    # the zero start is a kick, forgotten by the 3rd period: there the two runs agree loosely
    last = slice(800, 1200)
    assert np.max(np.abs(rows["PrcController.u1"][:20] - demo["PrcController.u1"][1:21])) > 10
    for j in (1, 2):
        y_fmpy, y_cosim = rows[f"ArmPlant.y{j}"][last], demo[f"ArmPlant.y{j}"][801:1201]
        assert np.max(np.abs(y_fmpy - y_cosim)) < 0.05, j
        e_cosim = y_cosim - demo[f"PrcController.r{j}"][801:1201]
        assert r["rms_last_period"][j - 1] == pytest.approx(rms(e_cosim), abs=2e-3)
    check_png(r["png"], (800, 450), [BLUE, ORANGE])


def test_rob_sweep_rms_increases_with_rob(tmp_path):
    r = rob_sweep.main(tmp_path)
    j1 = [r["rms"][rob][0] for rob in (1e3, 1e4, 1e5)]
    j2 = [r["rms"][rob][1] for rob in (1e3, 1e4, 1e5)]
    # on the nominal plant a larger rob tracks worse (docs/REPORT.md, paper-nominal table)
    assert j1[0] < j1[1] < j1[2] and j2[0] < j2[1] < j2[2]
    np.testing.assert_allclose(j1, [0.1335, 0.1843, 0.2221], atol=5e-4)
    np.testing.assert_allclose(j2, [0.2131, 0.2856, 0.3922], atol=5e-4)
    # the rob = 1e5 run really has rob = 1e5: its CSV differs from the default (1e4) run
    a, b = read_csv(tmp_path / "rob_100000.csv"), read_csv(tmp_path / "rob_10000.csv")
    assert not np.array_equal(a["PrcController.u1"], b["PrcController.u1"])
    check_png(r["png"], (600, 450), [BLUE, ORANGE])


def test_robust_configuration_tracks_from_the_first_period(tmp_path):
    r = robust_vs_table1.main(tmp_path)
    table1, robust = r["rms"]["Table 1"], r["rms"]["robust"]
    # README: robust mode with the periodic start, period 1 RMS 0.0049 / 0.0077 deg
    assert robust[0] == pytest.approx((0.0049, 0.0077), abs=5e-4)
    assert table1[2] == pytest.approx((0.1843, 0.2856), abs=5e-4)
    for p in range(3):
        for j in range(2):
            assert robust[p][j] < table1[p][j] / 10, (p, j)
    check_png(r["png"], (800, 600), [RED, GREEN])


def test_constrained_run_respects_the_limits(tmp_path):
    r = constrained.main(tmp_path)
    free, res = r["free"], r["res"]
    u, q = res["PrcController.u1"], res["PrcController.qp_status"]
    peak = np.max(np.abs(free["PrcController.u1"]))
    assert r["u_lim"] == pytest.approx(0.8 * peak)
    tol = 1e-6 * peak
    assert np.max(np.abs(u)) <= r["u_lim"] + tol
    assert np.max(np.abs(u)) >= r["u_lim"] - tol           # and reaches it
    assert np.max(np.abs(np.diff(u))) <= r["du_lim"] + tol
    # the limits are active (the free run violates them, the QP ran) and the QP never failed
    assert np.max(np.abs(np.diff(free["PrcController.u1"]))) > r["du_lim"]
    assert r["qp_samples"] > 0 and set(np.unique(q)) <= {0, 1}
    assert np.all(free["PrcController.qp_status"] == 0)
    # it still tracks (loosely: the limits cost accuracy)
    assert max(r["rms_last_period"]) < 10.0
    check_png(r["png"], (800, 700), [BLUE, RED])


def test_parallel_study_is_the_serial_loop_bit_for_bit(tmp_path):
    r = parallel_study.main(tmp_path, gains=[0.98, 1.0, 1.02], workers=3)
    assert r["identical"]
    for p, s in zip(r["parallel"], r["serial"]):
        assert np.array_equal(p[0], s[0]) and np.array_equal(p[1], s[1]) and p[2:] == s[2:]
    # different gains give different runs, and gain 1.0 is the nominal loop
    assert not np.array_equal(r["parallel"][0][0], r["parallel"][1][0])
    nominal = closed_loop_fmpy.simulate(stop=40.0)
    assert np.array_equal(r["parallel"][1][0], nominal["ArmPlant.y1"])
    check_png(r["png"], (600, 450), [BLUE, ORANGE])
