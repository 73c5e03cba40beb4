"""Amplitude and rate limits on u1: |u1| <= 80 % of the unconstrained peak and
|u1(k) - u1(k-1)| <= du1_max. The controller solves a QP only at the samples where the
unconstrained move would violate a limit (qp_status = 1; 0 = unconstrained optimum)."""
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from common import RESULTS, cosim, period_rms, savefig


def main(out_dir, amplitude=0.8, rate=0.8):
    free = cosim("systems/arm_prc.toml", f"{out_dir}/unconstrained")
    u_lim = amplitude * float(np.max(np.abs(free["PrcController.u1"])))  # 80 % of the peak
    du_lim = rate * float(np.max(np.abs(np.diff(free["PrcController.u1"]))))  # 80 % of the fastest move
    res = cosim("systems/arm_prc.toml", f"{out_dir}/constrained", f"PrcController.u1_min={-u_lim!r}",
                f"PrcController.u1_max={u_lim!r}", f"PrcController.du1_max={du_lim!r}")
    t, u, q = res["time"], res["PrcController.u1"], res["PrcController.qp_status"]

    fig, axes = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    axes[0].plot(t, free["PrcController.u1"], color="0.6", label="unconstrained")
    axes[0].plot(t, u, color="tab:blue", label="constrained")
    axes[0].axhline(u_lim, color="tab:red", ls="--")
    axes[0].axhline(-u_lim, color="tab:red", ls="--")
    axes[0].set(ylabel="u1")
    axes[1].plot(t[1:], np.diff(u), color="tab:blue")
    axes[1].axhline(du_lim, color="tab:red", ls="--")
    axes[1].axhline(-du_lim, color="tab:red", ls="--")
    axes[1].set(ylabel="Δu1")
    axes[2].step(t, q, where="post", color="tab:purple")
    axes[2].set(ylabel="qp_status", xlabel="t [s]", yticks=[0, 1, 2])
    for ax in axes:
        ax.grid(True)
    axes[0].legend(loc="upper right")
    axes[0].set_title("u1 with amplitude and rate limits (Table 1)")
    png = savefig(fig, out_dir, "constrained.png")
    plt.close(fig)
    return {"u_lim": u_lim, "du_lim": du_lim, "free": free, "res": res, "png": png,
            "qp_samples": int(np.sum(q == 1)), "rms_last_period": (period_rms(res, 1, 2), period_rms(res, 2, 2))}


if __name__ == "__main__":
    r = main(RESULTS)
    print(f"|u1| <= {r['u_lim']:.3f}, |du1| <= {r['du_lim']:.3f}: QP at {r['qp_samples']} samples,",
          "last-period RMS e1, e2 = %.4f, %.4f deg" % r["rms_last_period"])
