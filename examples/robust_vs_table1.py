"""The recommended robust configuration (systems/robust.toml: modal internal model, K = 40,
weighting 1/k^0.5, rob 1e5, start_periodic) beside the paper's Table 1 (systems/arm_prc.toml),
both for 3 periods (60 s). With the periodic start the robust loop tracks from period 1 on."""
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt

from common import RESULTS, cosim, period_rms, savefig

SYSTEMS = {"Table 1": "systems/arm_prc.toml", "robust": "systems/robust.toml"}


def main(out_dir):
    runs = {name: cosim(path, f"{out_dir}/{path.split('/')[1][:-5]}", stop=60) for name, path in SYSTEMS.items()}
    # RMS per period and joint: rms[name][period] = (joint 1, joint 2)
    rms = {name: [(period_rms(r, 1, p), period_rms(r, 2, p)) for p in range(3)] for name, r in runs.items()}

    fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for ax, joint in zip(axes, (1, 2)):
        for name, colour in (("Table 1", "tab:red"), ("robust", "tab:green")):
            r = runs[name]
            ax.plot(r["time"], r[f"ArmPlant.y{joint}"] - r[f"PrcController.r{joint}"], color=colour, label=name)
        ax.set(ylabel=f"e{joint} [deg]", ylim=(-2.5, 2.5))
        ax.grid(True)
        ax.legend(loc="upper right")
    axes[0].set_title("Tracking error: robust configuration vs Table 1")
    axes[1].set_xlabel("t [s]")
    png = savefig(fig, out_dir, "robust_vs_table1.png")
    plt.close(fig)
    return {"rms": rms, "png": png}


if __name__ == "__main__":
    for name, per in main(RESULTS)["rms"].items():
        print(name, " | ".join(f"period {p + 1}: {a:.4f} / {b:.4f} deg" for p, (a, b) in enumerate(per)))
