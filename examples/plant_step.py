"""ArmPlant alone: the unit step u1 = 1 with fmpy.simulate_fmu, against the analytic step
response that scipy.signal computes from the transfer functions in models/arm.toml."""
import tomllib

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import scipy.signal as sig
from fmpy import simulate_fmu

from common import FMU_DIR, RESULTS, ROOT, savefig


def analytic_step(num, den, t, w=16.0):
    """Step response of num/den at t. The coefficients span 1e-5 .. 1e8, so the model is
    frequency-scaled first (s = w s'): y(t) = y'(w t), the same function, better conditioned."""
    num = np.array(num) * w ** np.arange(len(num) - 1, -1, -1.0)
    den = np.array(den) * w ** np.arange(len(den) - 1, -1, -1.0)
    _, y = sig.step(sig.lti(num / den[0], den / den[0]), T=w * t)
    return y


def main(out_dir):
    model = tomllib.loads((ROOT / "models" / "arm.toml").read_text())
    # u1 = 1, u2 = 0 from t = 0; the plant starts at rest at y = 0
    u = np.array([(0.0, 1.0, 0.0), (20.0, 1.0, 0.0)], dtype=[("time", float), ("u1", float), ("u2", float)])
    res = simulate_fmu(str(FMU_DIR / "ArmPlant.fmu"), stop_time=20.0, step_size=0.05, output_interval=0.05,
                       input=u, start_values={"y1_start": 0.0, "y2_start": 0.0}, output=["y1", "y2"])
    t = res["time"]
    y1_ref = analytic_step(model["G11"]["num"], model["G11"]["den"], t)  # u1 -> y1
    y2_ref = analytic_step(model["G21"]["num"], model["G21"]["den"], t)  # u1 -> y2

    fig, ax = plt.subplots(figsize=(8, 4.5))
    ax.plot(t, res["y1"], color="tab:blue", lw=2, label="y1 (FMU)")
    ax.plot(t, res["y2"], color="tab:orange", lw=2, label="y2 (FMU)")
    ax.plot(t, y1_ref, "k--", lw=1, label="analytic (scipy.signal)")
    ax.plot(t, y2_ref, "k--", lw=1)
    ax.set(xlabel="t [s]", ylabel="joint angle [deg]", title="ArmPlant: unit step on u1")
    ax.grid(True)
    ax.legend()
    png = savefig(fig, out_dir, "plant_step.png")
    plt.close(fig)
    return {"time": t, "y1": res["y1"], "y2": res["y2"], "y1_analytic": y1_ref, "y2_analytic": y2_ref,
            "max_error": float(max(np.max(np.abs(res["y1"] - y1_ref)), np.max(np.abs(res["y2"] - y2_ref)))),
            "png": png}


if __name__ == "__main__":
    print("max |FMU - analytic| =", main(RESULTS)["max_error"])
