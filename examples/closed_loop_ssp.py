"""The same closed loop through the SSP package target/fmu/ArmPrc.ssp with fmpy's SSP master.

fmpy's master starts every connector at 0.0 (a kick the loop forgets within two periods) and
stamps row k with the step's START time t_k although it holds the values after the step,
i.e. cosim's values at t_(k+1) (docs/master.md, "fmpy's SSP master and cosim")."""
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from fmpy.ssp.simulation import simulate_ssp
from fmpy.ssp.ssd import read_ssv

from common import FMU_DIR, PERIOD, RESULTS, savefig

SSP = FMU_DIR / "ArmPrc.ssp"


def main(out_dir, parameter_set="Table1"):
    # fmpy does not apply the SSD's parameter binding itself: pass the set explicitly
    pset = read_ssv(str(SSP), resource=f"resources/{parameter_set}.ssv")
    rows = simulate_ssp(str(SSP), stop_time=60.0, step_size=0.05, parameter_set=pset)
    t = rows["time"] + 0.05                         # the time the row's values belong to
    e1 = rows["ArmPlant.y1"] - rows["PrcController.r1"]
    e2 = rows["ArmPlant.y2"] - rows["PrcController.r2"]
    last = slice(2 * PERIOD, 3 * PERIOD)           # rows of t in (40, 60]

    fig, ax = plt.subplots(figsize=(8, 4.5))
    ax.plot(t, e1, color="tab:blue", label="e1 = y1 - r1")
    ax.plot(t, e2, color="tab:orange", label="e2 = y2 - r2")
    ax.set(xlabel="t [s]", ylabel="tracking error [deg]", ylim=(-5, 5),
           title="Closed loop through ArmPrc.ssp (fmpy.ssp), kick at t = 0 clipped")
    ax.grid(True)
    ax.legend()
    png = savefig(fig, out_dir, "closed_loop_ssp.png")
    plt.close(fig)
    return {"rows": rows, "time": t, "png": png,
            "rms_last_period": (float(np.sqrt(np.mean(e1[last] ** 2))), float(np.sqrt(np.mean(e2[last] ** 2))))}


if __name__ == "__main__":
    print("last-period RMS e1, e2 [deg]:", main(RESULTS)["rms_last_period"])
