"""One hour of simulated time (72 000 steps of 0.05 s) of the default system, ArmPlant +
PrcController with Table 1 parameters, through the Rust master (target/release/cosim)
and through the fmpy-based Python master (tests/fmpy_master.py) on the same FMUs.
Checks that both give the same time series to 1e-12 and prints both wall times and the
ratio. Run through bench/cosim_vs_fmpy.sh (builds what it needs)."""
import pathlib
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))
from conftest import Unpacked  # noqa: E402
from fmpy_master import DEMO_RECORD, arm_loop  # noqa: E402

STOP = 3600.0
COSIM = ROOT / "target" / "release" / "cosim"


def rust_run(out):
    t0 = time.perf_counter()
    subprocess.run([str(COSIM), "run", "--stop-time", str(STOP), "--plot", "none", "--out", str(out)],
                   check=True, capture_output=True, text=True)
    return time.perf_counter() - t0


def main(repeats):
    plant, ctrl = Unpacked("ArmPlant"), Unpacked("PrcController")
    with tempfile.TemporaryDirectory() as tmp:
        out = pathlib.Path(tmp) / "hour"
        rust_times = [rust_run(out) for _ in range(repeats)]
        with open(f"{out}.csv") as f:
            header = f.readline().strip().split(",")
        data = np.loadtxt(f"{out}.csv", delimiter=",", skiprows=1)
    rust = {name: data[:, i] for i, name in enumerate(header)}

    t0 = time.perf_counter()
    py = arm_loop(plant, ctrl, periods=STOP / 20.0)
    fmpy_time = time.perf_counter() - t0

    worst = 0.0
    for name in ["time"] + DEMO_RECORD:
        a, b = rust[name], py[name]
        assert a.shape == b.shape, f"{name}: {a.shape} vs {b.shape}"
        err = float(np.max(np.abs(a - b) / np.maximum(1.0, np.abs(b))))
        worst = max(worst, err)
        assert err <= 1e-12, f"{name}: masters differ by {err:.3e}"
    rust_median = statistics.median(rust_times)
    steps = len(rust["time"]) - 1
    print(f"{steps} steps ({STOP:.0f} s simulated) of ArmPlant + PrcController, Table 1")
    print(f"outputs agree: largest relative difference {worst:.1e} (limit 1e-12)")
    print(f"Rust master (cosim run, load + design + run + CSV): median {rust_median * 1e3:.0f} ms of {repeats} runs "
          f"({', '.join(f'{t * 1e3:.0f}' for t in rust_times)} ms)")
    print(f"fmpy master (tests/fmpy_master.py):                 {fmpy_time * 1e3:.0f} ms")
    print(f"ratio fmpy / Rust: {fmpy_time / rust_median:.1f}x")
    plant.cleanup()
    ctrl.cleanup()


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 5)
