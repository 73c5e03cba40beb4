"""One hour of simulated time (72 000 steps of 0.05 s) of the default system, ArmPlant +
PrcController with Table 1 parameters, through the Rust master (target/release/cosim), the
lean fmpy loop (bench/fmpy_lean_loop.py: fmpy's ctypes bindings, preallocated buffers) and,
unless --no-master, the general fmpy-based Python master (tests/fmpy_master.py), on the same
FMUs. Checks that they give the same time series to 1e-12 and prints the wall times and the
ratios. Both the Rust master and the lean loop are timed end to end, as processes (start,
load, run, CSV), median of REPEATS runs each, the two alternating run by run. Run through
bench/cosim_vs_fmpy.sh (builds what it needs).

Usage: python bench/cosim_vs_fmpy.py [REPEATS] [--no-master]"""
import argparse
import pathlib
import re
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))
from conftest import FMU_DIR, Unpacked  # noqa: E402
from fmpy_master import DEMO_RECORD, arm_loop  # noqa: E402

STOP = 3600.0
COSIM = ROOT / "target" / "release" / "cosim"
LEAN = ROOT / "bench" / "fmpy_lean_loop.py"
TARGET_RATIO = 20.0


def read_csv(path):
    with open(path) as f:
        header = f.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1)
    return {name: data[:, i] for i, name in enumerate(header)}


def timed(cmd):
    t0 = time.perf_counter()
    p = subprocess.run(cmd, check=True, capture_output=True, text=True)
    return time.perf_counter() - t0, p.stdout


def compare(ours, ref, names, what):
    worst = 0.0
    for name in names:
        a, b = ours[name], ref[name]
        assert a.shape == b.shape, f"{what}: {name}: {a.shape} vs {b.shape}"
        err = float(np.max(np.abs(a - b) / np.maximum(1.0, np.abs(b))))
        worst = max(worst, err)
        assert err <= 1e-12, f"{what}: {name} differs by {err:.3e}"
    return worst


def fmt_runs(times):
    return f"median {statistics.median(times) * 1e3:.0f} ms of {len(times)} runs " \
           f"({', '.join(f'{t * 1e3:.0f}' for t in times)} ms)"


def main(repeats, with_master):
    with tempfile.TemporaryDirectory() as tmp:
        out = pathlib.Path(tmp) / "hour"
        lean_csv = pathlib.Path(tmp) / "lean.csv"
        rust_times, lean_runs = [], []
        # Interleaved, so that both see the same machine (a shared VM's speed drifts by
        # tens of percent within minutes).
        for _ in range(repeats):
            rust_times.append(timed([str(COSIM), "run", str(ROOT / "systems" / "arm_prc.toml"),
                                     "--stop-time", str(STOP), "--out", str(out)])[0])
            lean_runs.append(timed([sys.executable, str(LEAN), "--fmu-dir", str(FMU_DIR),
                                    "--stop-time", str(STOP), "--out", str(lean_csv)]))
        rust = read_csv(f"{out}.csv")
        lean = read_csv(lean_csv)
    lean_times = [t for t, _ in lean_runs]
    lean_loops = [float(re.search(r"loop (\d+) ms", s).group(1)) / 1e3 for _, s in lean_runs]

    steps = len(rust["time"]) - 1
    common = ["time", "ArmPlant.y1", "ArmPlant.y2", "PrcController.u1", "PrcController.u2",
              "PrcController.r1", "PrcController.r2"]
    worst_lean = compare(rust, lean, common, "cosim vs lean fmpy loop")
    print(f"{steps} steps ({STOP:.0f} s simulated) of ArmPlant + PrcController, Table 1")
    print(f"cosim and the lean fmpy loop agree (time, y1, y2, u1, u2, r1, r2): "
          f"largest relative difference {worst_lean:.1e} (limit 1e-12)")
    if with_master:
        plant, ctrl = Unpacked("ArmPlant"), Unpacked("PrcController")
        t0 = time.perf_counter()
        py = arm_loop(plant, ctrl, periods=STOP / 20.0)
        master_time = time.perf_counter() - t0
        plant.cleanup()
        ctrl.cleanup()
        worst = compare(rust, py, ["time"] + DEMO_RECORD, "cosim vs fmpy master")
        print(f"cosim and the fmpy master agree ({len(DEMO_RECORD)} series): largest relative difference "
              f"{worst:.1e} (limit 1e-12)")
    rust_median, lean_median = statistics.median(rust_times), statistics.median(lean_times)
    print(f"Rust master (cosim run, process: load + design + run + CSV): {fmt_runs(rust_times)}")
    print(f"lean fmpy loop (process: start + load + loop + CSV):         {fmt_runs(lean_times)}; "
          f"the loop alone median {statistics.median(lean_loops) * 1e3:.0f} ms")
    if with_master:
        print(f"fmpy master (tests/fmpy_master.py, in process):              {master_time * 1e3:.0f} ms")
    ratio = lean_median / rust_median
    print(f"ratio lean fmpy / Rust: {ratio:.1f}x (target >= {TARGET_RATIO:.0f}x: "
          f"{'met' if ratio >= TARGET_RATIO else 'NOT met'})")
    if with_master:
        print(f"ratio fmpy master / Rust: {master_time / rust_median:.1f}x")


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("repeats", nargs="?", type=int, default=5)
    ap.add_argument("--no-master", action="store_true", help="skip the (slow) general fmpy master")
    a = ap.parse_args()
    main(a.repeats, not a.no_master)
