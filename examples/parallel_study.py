"""A parameter study run in parallel with concurrent.futures.ProcessPoolExecutor: the plant's
input gain (gain1 = gain2) against the Table 1 controller, one fmpy closed loop per worker.
Each run is deterministic, so the parallel results equal the serial loop's bit for bit."""
from concurrent.futures import ProcessPoolExecutor

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from closed_loop_fmpy import simulate
from common import RESULTS, period_rms, savefig

GAINS = [0.96, 0.98, 1.0, 1.02, 1.04]


def run(gain):
    """One point of the study (a top-level function, so worker processes can import it)."""
    res = simulate({"ArmPlant.gain1": gain, "ArmPlant.gain2": gain}, stop=40.0)
    return res["ArmPlant.y1"], res["ArmPlant.y2"], period_rms(res, 1, 1), period_rms(res, 2, 1)


def main(out_dir, gains=GAINS, workers=4):
    with ProcessPoolExecutor(max_workers=workers) as pool:
        parallel = list(pool.map(run, gains))     # results in the order of `gains`
    serial = [run(g) for g in gains]
    identical = all(np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1]) and a[2:] == b[2:]
                    for a, b in zip(parallel, serial))

    fig, ax = plt.subplots(figsize=(6, 4.5))
    ax.plot(gains, [p[2] for p in parallel], "o-", color="tab:blue", label="joint 1")
    ax.plot(gains, [p[3] for p in parallel], "s-", color="tab:orange", label="joint 2")
    ax.set(xlabel="plant input gain", ylabel="RMS e, period 2 [deg]", title="Gain study (parallel)")
    ax.grid(True)
    ax.legend()
    png = savefig(fig, out_dir, "parallel_study.png")
    plt.close(fig)
    return {"gains": list(gains), "parallel": parallel, "serial": serial, "identical": identical, "png": png}


if __name__ == "__main__":
    r = main(RESULTS)
    print("parallel == serial bit for bit:", r["identical"])
    for g, p in zip(r["gains"], r["parallel"]):
        print(f"gain {g}: RMS e1 = {p[2]:.4f}, e2 = {p[3]:.4f} deg")
