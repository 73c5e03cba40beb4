"""PrcController.fmu with ArmPlant.fmu in a hand-written fmpy co-simulation master."""
import numpy as np
import pytest
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from conftest import ROOT
from fmpy_master import arm_loop
from fmu_helpers import LogRecorder, Slave, refused_at_initialization

N = 400  # samples per period


def rms_last_period(res, j, period_index=-1):
    e = res[f"ArmPlant.y{j}"] - res[f"PrcController.r{j}"]
    k = len(e) - 1 if period_index == -1 else (period_index + 1) * N
    seg = e[k - N:k]
    return float(np.sqrt(np.mean(seg ** 2)))


def test_validate_fmu_finds_no_problem(controller_fmu):
    assert validate_fmu(str(controller_fmu.path)) == []


@pytest.fixture(scope="module")
def table1(plant_fmu, controller_fmu):
    return arm_loop(plant_fmu, controller_fmu, periods=5)


def test_table1_loop_is_bounded_periodic_and_tracks(table1):
    for name in ["ArmPlant.y1", "ArmPlant.y2", "PrcController.u1", "PrcController.u2"]:
        assert np.all(np.isfinite(table1[name]))
        assert np.max(np.abs(table1[name])) < 1e3
    for name in ["ArmPlant.y1", "ArmPlant.y2", "PrcController.u1", "PrcController.u2"]:
        x = table1[name]
        # periodic steady state: the last two periods agree
        assert np.max(np.abs(x[-N:] - x[-2 * N:-N])) < 1e-6, name
    for j in (1, 2):
        assert rms_last_period(table1, j) < 1.0
    # docs/interface.md §7 quotes about 0.18 / 0.29 deg for Table 1
    assert abs(rms_last_period(table1, 1) - 0.18) < 0.01
    assert abs(rms_last_period(table1, 2) - 0.29) < 0.01


def test_the_loop_removes_the_error_at_the_embedded_harmonics_only(controller_fmu, table1):
    """The internal model principle (paper eq. 4): D(z^-1) = (1 - z^-1) prod_k (1 - 2cos(2 pi k/N)
    z^-1 + z^-2) holds DC and the harmonics k = 1..K of the period, so in the periodic steady
    state of the stable, unconstrained loop the sampled error e = y - r has no component at
    those frequencies, whatever the gains are. An analytic property of the design, checked on
    the DFT of the last period, independent of how the controller computes its moves."""
    k_max = int(controller_fmu.var["harmonics"].start)  # K = 2, Table 1
    for j in (1, 2):
        r = table1[f"PrcController.r{j}"][-N:]
        e = table1[f"ArmPlant.y{j}"][-N:] - r
        big_e, big_r = np.abs(np.fft.rfft(e)), np.abs(np.fft.rfft(r))
        for k in range(k_max + 1):
            # the reference has the harmonic (DC: the mean posture), the error not
            assert big_r[k] > 10.0, (j, k, big_r[k])
            assert big_e[k] < 1e-8 * big_r[k], (j, k, big_e[k], big_r[k])
        # Harmonics above K are only attenuated (the notches are exact zeros, the rest of
        # |S| is not): there the error is more than 1e-5 of the reference, 3 decades above.
        for k in range(k_max + 1, k_max + 4):
            assert big_e[k] > 1e-5 * big_r[k], (j, k, big_e[k], big_r[k])


def test_modal_k10_is_stable_and_beats_k2_after_20_periods(plant_fmu, controller_fmu):
    k2 = arm_loop(plant_fmu, controller_fmu, periods=20)
    k10 = arm_loop(plant_fmu, controller_fmu, periods=20,
                   controller_params={"harmonics": 10, "internal_model": 1})
    for j in (1, 2):
        assert np.all(np.isfinite(k10[f"ArmPlant.y{j}"]))
        assert np.max(np.abs(k10[f"ArmPlant.y{j}"])) < 200
        assert rms_last_period(k10, j) < rms_last_period(k2, j)
    # bounded and settled: the last period is no worse than the one before
    for j in (1, 2):
        assert rms_last_period(k10, j) <= rms_last_period(k10, j, period_index=18) * 1.01


def test_amplitude_limits_hold_and_loop_stays_bounded(plant_fmu, controller_fmu, table1):
    limits = {}
    for j in (1, 2):
        u = table1[f"PrcController.u{j}"]
        limits[f"u{j}_max"] = 0.8 * np.max(u)
        limits[f"u{j}_min"] = 0.8 * np.min(u)
    res = arm_loop(plant_fmu, controller_fmu, periods=3, controller_params=limits)
    for j in (1, 2):
        u = res[f"PrcController.u{j}"]
        assert np.all(u <= limits[f"u{j}_max"] + 1e-9)
        assert np.all(u >= limits[f"u{j}_min"] - 1e-9)
        assert np.all(np.isfinite(res[f"ArmPlant.y{j}"]))
        assert np.max(np.abs(res[f"ArmPlant.y{j}"])) < 200
    status = res["PrcController.qp_status"]
    assert np.any(status == 1), "some moves needed the QP"
    assert not np.any(status == 2), "no QP failed"
    assert 0.2 < np.mean(status == 1) < 0.8, "about half of the steps hit a limit"


@pytest.mark.parametrize("params, needle", [
    ({"period": 20.01}, "period"),
    ({"Ts": 0.03}, "period"),
    ({"Np": 4, "Nc": 6}, "Nc"),
    ({"rob": 0.0}, "rob"),
    ({"observer_weighting": 1}, "observer_weighting"),
    ({"period": 4.0, "harmonics": 50}, "harmonics"),
    ({"model_file": "missing.toml"}, "missing.toml"),
])
def test_bad_parameters_are_rejected_at_initialization(controller_fmu, params, needle):
    errors, log = refused_at_initialization(controller_fmu, params)
    assert errors and needle in errors[-1], log
    assert "fmi2ExitInitializationMode" in errors[-1]


def test_step_size_must_be_a_multiple_of_ts(plant_fmu, controller_fmu):
    rec = LogRecorder()
    s = Slave(controller_fmu, "h", logger=rec.callbacks)
    s.init()
    with pytest.raises(FMICallException):
        s.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.03)
    assert "not a whole multiple of Ts" in rec.text()
    s.free()

    # h = 0.1 runs two samples with y held: equal to two steps of 0.05 with y held
    def run(steps):
        c = Slave(controller_fmu, "c")
        c.init()
        out = []
        for h in steps:
            c.set(y1=-39.0, y2=94.0)
            c.step(h)
            out.append(c.get("u1", "u2", "mu1", "mu2", "r1", "r2"))
        c.free()
        return np.array(out)

    two = run([0.05] * 40)
    one = run([0.1] * 20)
    assert np.array_equal(one, two[1::2])


def test_reference_and_rest_start(controller_fmu):
    s = Slave(controller_fmu, "rest")
    s.init()
    r = s.get("r1", "r2")
    assert r == [-40.019487185716294, 95.07413519068092]
    u = s.get("u1", "u2")
    np.testing.assert_allclose(u, r, atol=1e-9)  # Gm(1) = I to rounding: u* = r(0)
    assert s.get("qp_status") == 0
    s.free()
