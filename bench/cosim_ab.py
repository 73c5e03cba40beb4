"""Two builds of the Rust master on the same hour, runs interleaved so both see the same
machine load: `cosim run SYSTEM --stop-time 3600 -v` of build A, then of build B, REPEATS
times. Prints per build the medians of the phases cosim reports (load, initialization,
stepping, PNG, its own total) and of the process wall time, and the load average before
and after. Used for the before/after figures of docs/performance.md, e.g. the binaries
and FMUs of main (copied aside) against this tree's:

    python3 bench/cosim_ab.py BASE/cosim BASE/arm_prc.toml target/release/cosim systems/arm_prc.toml 11

where BASE/arm_prc.toml is systems/arm_prc.toml with its `fmu = ` paths pointing to the
copied FMUs. Both builds write into one temporary folder (their CSV and PNG are not
compared here; bench/cosim_vs_fmpy.sh checks the outputs)."""
import argparse
import os
import re
import statistics
import subprocess
import tempfile
import time

PHASES = re.compile(
    r"load ([0-9.]+) ms, initialization ([0-9.]+) ms, \d+ steps ([0-9.]+) ms.*"
    r"PNG ([0-9.]+) ms, total ([0-9.]+) ms")
NAMES = ["load", "initialization", "stepping", "PNG", "cosim total", "process wall"]


def run(cosim, system, cwd):
    t0 = time.perf_counter()
    p = subprocess.run([cosim, "run", system, "--stop-time", "3600", "-v"], cwd=cwd,
                       capture_output=True, text=True, check=True)
    wall = (time.perf_counter() - t0) * 1e3
    m = PHASES.search(p.stderr)
    assert m, f"no timings in the output of {cosim}: {p.stderr[-500:]}"
    return [float(x) for x in m.groups()] + [wall]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("cosim_a")
    ap.add_argument("system_a")
    ap.add_argument("cosim_b")
    ap.add_argument("system_b")
    ap.add_argument("repeats", nargs="?", type=int, default=11)
    a = ap.parse_args()
    builds = {"A": (os.path.abspath(a.cosim_a), os.path.abspath(a.system_a)),
              "B": (os.path.abspath(a.cosim_b), os.path.abspath(a.system_b))}
    rows = {k: [] for k in builds}
    before = os.getloadavg()
    with tempfile.TemporaryDirectory() as cwd:
        for _ in range(a.repeats):
            for k, (cosim, system) in builds.items():
                rows[k].append(run(cosim, system, cwd))
    after = os.getloadavg()
    print(f"medians of {a.repeats} interleaved runs [ms]; load average before "
          f"{before[0]:.1f}, after {after[0]:.1f}")
    print(f"{'':8}" + "".join(f"{n:>16}" for n in NAMES))
    for k, (cosim, system) in builds.items():
        med = [statistics.median(c) for c in zip(*rows[k])]
        print(f"{k} {'':6}" + "".join(f"{x:16.1f}" for x in med) + f"   {cosim} {system}")
    med_a = [statistics.median(c) for c in zip(*rows["A"])]
    med_b = [statistics.median(c) for c in zip(*rows["B"])]
    print("B / A   " + "".join(f"{b / x:16.2f}" if x else f"{'-':>16}"
                               for x, b in zip(med_a, med_b)))


if __name__ == "__main__":
    main()
