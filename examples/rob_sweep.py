"""PrcController.rob (the observer's robustness weight) in 1e3, 1e4, 1e5 through the cosim
binary on the Table 1 demo system; the tracking error RMS of the last (3rd) period.
On the nominal plant a larger rob tracks worse (docs/REPORT.md: 0.13 / 0.18 / 0.22 deg, joint 1)."""
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt

from common import RESULTS, cosim, period_rms, savefig

ROBS = [1e3, 1e4, 1e5]


def main(out_dir):
    rms = {}
    for rob in ROBS:
        res = cosim("systems/arm_prc.toml", f"{out_dir}/rob_{rob:g}", f"PrcController.rob={rob:g}")
        rms[rob] = (period_rms(res, 1, 2), period_rms(res, 2, 2))

    fig, ax = plt.subplots(figsize=(6, 4.5))
    ax.semilogx(ROBS, [rms[r][0] for r in ROBS], "o-", color="tab:blue", label="joint 1")
    ax.semilogx(ROBS, [rms[r][1] for r in ROBS], "s-", color="tab:orange", label="joint 2")
    ax.set(xlabel="rob", ylabel="RMS e, last period [deg]", title="Tracking error against rob (Table 1)")
    ax.grid(True, which="both")
    ax.legend()
    png = savefig(fig, out_dir, "rob_sweep.png")
    plt.close(fig)
    return {"rms": rms, "png": png}


if __name__ == "__main__":
    for rob, (j1, j2) in main(RESULTS)["rms"].items():
        print(f"rob = {rob:g}: RMS e1 = {j1:.4f} deg, e2 = {j2:.4f} deg")
