"""ArmPlant.fmu through fmpy: validation, exactness against the analytic model, parameters,
FMU state and instance independence."""
import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu

from fmu_helpers import Slave, dc_gain, run_plant, step_response


def test_validate_fmu_finds_no_problem(plant_fmu):
    assert validate_fmu(str(plant_fmu.path)) == []


def test_simulate_fmu_step_matches_analytic_response(plant_fmu):
    # u1 = 1 from t = 0 (a constant input signal), plant at rest at y = 0.
    signal = np.array([(0.0, 1.0, 0.0), (20.0, 1.0, 0.0)],
                      dtype=[("time", float), ("u1", float), ("u2", float)])
    res = simulate_fmu(str(plant_fmu.path), stop_time=20.0, step_size=0.05, output_interval=0.05,
                       input=signal, start_values={"y1_start": 0.0, "y2_start": 0.0},
                       output=["y1", "y2"])
    t = res["time"]
    # The zero-order hold of a constant input is exact, so the FMU samples the continuous
    # step response; 1e-6 leaves room only for the rounding of the root finding here.
    np.testing.assert_allclose(res["y1"], step_response(0, 0, t), rtol=0, atol=1e-6)
    np.testing.assert_allclose(res["y2"], step_response(1, 0, t), rtol=0, atol=1e-6)
    assert abs(res["y1"][-1] - dc_gain()[0, 0]) < 1e-3  # settled at G11(0) = 1


def steps(u1_of_t):
    return lambda t: {"u1": u1_of_t(t), "u2": -0.5 * u1_of_t(t)}


def piecewise(t):
    # changes only at multiples of 0.05 s
    k = round(t / 0.05)
    return [0.3, -0.2, 0.7, 0.0][(k // 37) % 4]


def test_step_size_independence(plant_fmu):
    a = Slave(plant_fmu, "a")
    a.init()
    ta, ya = run_plant(a, steps(piecewise), 0.05, 400)
    b = Slave(plant_fmu, "b")
    b.init()
    # with h = 0.01 the input must still change only at multiples of 0.05
    tb, yb = run_plant(b, lambda t: steps(piecewise)(0.05 * np.floor(t / 0.05 + 1e-9)), 0.01, 2000)
    # The exact ZOH is exact for piecewise-constant inputs: only rounding differs
    # (the plant holds ~1e2 deg, 1e-9 is 1e-11 relative).
    np.testing.assert_allclose(yb[::5], ya, rtol=0, atol=1e-9)
    a.free()
    b.free()


def test_gain_scales_the_response(plant_fmu):
    a = Slave(plant_fmu, "nominal")
    a.init(y1_start=0.0, y2_start=0.0)
    _, ya = run_plant(a, lambda t: {"u1": 1.0}, 0.05, 200)
    b = Slave(plant_fmu, "gain")
    b.init(y1_start=0.0, y2_start=0.0, gain1=2.5)
    _, yb = run_plant(b, lambda t: {"u1": 1.0}, 0.05, 200)
    # linear in v1 = gain1 * u1: exactly 2.5 times the nominal response (rounding only)
    np.testing.assert_allclose(yb, 2.5 * ya, rtol=1e-12, atol=1e-13)
    a.free()
    b.free()


@pytest.mark.parametrize("tau", [0.12, 0.05, 0.013])
def test_dead_time_shifts_the_response(plant_fmu, tau):
    s = Slave(plant_fmu, "delay")
    s.init(y1_start=0.0, y2_start=0.0, dead_time=tau)
    t, y = run_plant(s, lambda t: {"u1": 1.0}, 0.05, 200)
    # u1 switches from the at-rest value 0 to 1 at t = 0, seen at the plant at t = tau.
    np.testing.assert_allclose(y[:, 0], step_response(0, 0, t - tau), rtol=0, atol=1e-6)
    np.testing.assert_allclose(y[:, 1], step_response(1, 0, t - tau), rtol=0, atol=1e-6)
    s.free()


def test_input_disturbance_adds_like_an_undelayed_input(plant_fmu):
    s = Slave(plant_fmu, "dist")
    s.init(y1_start=0.0, y2_start=0.0, dead_time=0.5)
    t, y = run_plant(s, lambda t: {"d2": 0.4}, 0.05, 200)
    # d enters v = gain*u(t - dead_time) + d without the dead time
    np.testing.assert_allclose(y[:, 0], 0.4 * step_response(0, 1, t), rtol=0, atol=1e-6)
    np.testing.assert_allclose(y[:, 1], 0.4 * step_response(1, 1, t), rtol=0, atol=1e-6)
    s.free()


def test_at_rest_start_holds_for_any_gain(plant_fmu):
    s = Slave(plant_fmu, "rest")
    s.init(gain1=0.8, gain2=1.3)
    # the drive that holds y_start: u* = G(0)^-1 y_start / gain
    y0 = np.array(s.get("y1", "y2"))
    np.testing.assert_allclose(y0, [-40.019487185716294, 95.07413519068092], atol=1e-12)
    u_star = np.linalg.solve(dc_gain(), y0) / np.array([0.8, 1.3])
    _, y = run_plant(s, lambda t: {"u1": u_star[0], "u2": u_star[1]}, 0.05, 400)
    np.testing.assert_allclose(y, np.tile(y0, (401, 1)), rtol=0, atol=1e-9)
    s.free()


def test_noise_statistics_and_seed(plant_fmu):
    def noisy(seed, std):
        s = Slave(plant_fmu, f"noise{seed}")
        s.init(y1_start=0.0, y2_start=0.0, noise_std=std, noise_seed=seed)
        _, y = run_plant(s, lambda t: {}, 0.05, 2000)
        s.free()
        return y

    y = noisy(7, 0.1)
    n = y.size
    # at rest at 0 with zero input the output is pure noise
    assert abs(y.mean()) < 5 * 0.1 / np.sqrt(n)  # 5 sigma of the sample mean
    assert abs(y.std() / 0.1 - 1.0) < 5 / np.sqrt(2 * n)  # 5 sigma of the sample std
    assert np.array_equal(y, noisy(7, 0.1)), "same seed, same noise"
    assert not np.array_equal(y, noisy(8, 0.1)), "another seed, other noise"
    np.testing.assert_array_equal(noisy(7, 0.0), 0.0)


def test_fmu_state_restores_the_continuation_bit_for_bit(plant_fmu):
    def inputs(t):
        return {"u1": np.sin(t), "u2": np.cos(0.3 * t), "d1": 0.1 * t}

    s = Slave(plant_fmu, "state")
    s.init(dead_time=0.07, noise_std=0.05, noise_seed=3)
    run_plant(s, inputs, 0.05, 100)  # to t = 5 s
    state = s.fmu.getFMUstate()
    t5 = s.t
    _, first = run_plant(s, inputs, 0.05, 200)
    s.fmu.setFMUstate(state)
    s.t = t5
    _, again = run_plant(s, inputs, 0.05, 200)
    assert np.array_equal(first, again)

    # serialize -> deserialize in a fresh instance
    data = s.fmu.serializeFMUstate(state)
    s.fmu.freeFMUstate(state)
    fresh = Slave(plant_fmu, "fresh")
    fresh.init(dead_time=0.07, noise_std=0.05, noise_seed=3)
    st = fresh.fmu.deSerializeFMUstate(data)
    fresh.fmu.setFMUstate(st)
    fresh.fmu.freeFMUstate(st)
    fresh.t = t5
    _, restored = run_plant(fresh, inputs, 0.05, 200)
    assert np.array_equal(first, restored)
    s.free()
    fresh.free()


def test_two_instances_do_not_interfere(plant_fmu):
    def solo(name, u):
        s = Slave(plant_fmu, name)
        s.init(noise_std=0.01, noise_seed=5)
        _, y = run_plant(s, lambda t: {"u1": u}, 0.05, 100)
        s.free()
        return y

    ya, yb = solo("a", 0.2), solo("b", -0.4)
    a, b = Slave(plant_fmu, "A"), Slave(plant_fmu, "B")
    a.init(noise_std=0.01, noise_seed=5)
    b.init(noise_std=0.01, noise_seed=5)
    out_a, out_b = [a.get("y1", "y2")], [b.get("y1", "y2")]
    for _ in range(100):
        a.set(u1=0.2)
        b.set(u1=-0.4)
        a.step(0.05)
        b.step(0.05)
        out_a.append(a.get("y1", "y2"))
        out_b.append(b.get("y1", "y2"))
    assert np.array_equal(np.array(out_a), ya)
    assert np.array_equal(np.array(out_b), yb)
    a.free()
    b.free()
