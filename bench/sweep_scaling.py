"""Scaling of `prc-fmu sweep` (a measurement, not a test): a 200-run sweep of the default
system (rob: 20 values 1e3…1e5 × noise_seed 1…10, measurement noise on, 60 s each) with
1 and 2 jobs and on a Dask LocalCluster of 2 single-threaded workers; median of REPEATS.
Also: where a run's time goes (load, init = the controller's design, stepping, metrics,
the rest = system set-up and unloading) and the per-task overhead of the cluster.

    cargo run --release -- package
    tests/.venv/bin/python bench/sweep_scaling.py [REPEATS]     # needs dask (tests/requirements.txt)
"""
import csv
import os
import pathlib
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
BINARY = ROOT / "target" / "release" / "prc-fmu"
sys.path.insert(0, str(ROOT / "python"))

SWEEP = f"""
system = "{ROOT / 'systems' / 'arm_prc.toml'}"
stop = 60.0
[set]
"ArmPlant.noise_std" = 0.1
[axes]
"PrcController.rob" = {{ from = 1e3, to = 1e5, num = 20, log = true }}
"ArmPlant.noise_seed" = {{ from = 1, to = 10 }}
"""


def rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def local(sweep, jobs, out):
    t = time.perf_counter()
    subprocess.run([str(BINARY), "sweep", str(sweep), "--jobs", str(jobs), "--quiet", "--no-plot",
                    "--out", str(out)], check=True)
    return time.perf_counter() - t


def main():
    repeats = int(sys.argv[1]) if len(sys.argv) > 1 else 3
    tmp = pathlib.Path(tempfile.mkdtemp(prefix="sweep-bench-"))
    sweep = tmp / "bench.toml"
    sweep.write_text(SWEEP)
    print(f"cores: {os.cpu_count()}, load average before: {os.getloadavg()[0]:.2f}")
    times = {1: [], 2: []}
    for _ in range(repeats):
        for j in (1, 2):
            times[j].append(local(sweep, j, tmp / f"j{j}"))
    m1, m2 = statistics.median(times[1]), statistics.median(times[2])
    print(f"200 runs, --jobs 1: median {m1:.2f} s  (all: {', '.join(f'{t:.2f}' for t in times[1])})")
    print(f"200 runs, --jobs 2: median {m2:.2f} s  (all: {', '.join(f'{t:.2f}' for t in times[2])})")
    print(f"speed-up 2 jobs / 1 job: {m1 / m2:.2f}x")

    r = rows(tmp / "j1" / "sweep.csv")
    ms = lambda k: statistics.median(float(x[k]) for x in r) * 1e3  # noqa: E731
    rest = statistics.median((float(x["wall_s"]) - sum(float(x[k]) for k in
                              ("load_s", "init_s", "step_s", "metrics_s"))) for x in r) * 1e3
    print(f"per run (jobs 1, medians): wall {ms('wall_s'):.1f} ms = load {ms('load_s'):.1f} "
          f"+ init {ms('init_s'):.1f} + step {ms('step_s'):.1f} + metrics {ms('metrics_s'):.2f} "
          f"+ rest (system set-up, FMU unload and clean-up) {rest:.1f} ms")

    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:
        print("dask is not installed: no cluster figures")
        return
    import prc_sweep

    t = time.perf_counter()
    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None)
    client = Client(cluster)
    start = time.perf_counter() - t
    try:
        ct, over = [], []
        for _ in range(repeats):
            t = time.perf_counter()
            st = prc_sweep.collect(client, BINARY, sweep, tmp / "dist", batch=25, ship=True)
            ct.append(time.perf_counter() - t)
            walls = sum(float(x["wall_s"]) for x in rows(tmp / "dist" / "sweep.csv"))
            over.append((sum(st["task_seconds"]) - walls) / st["batches"])
        one = []
        for _ in range(5):
            t = time.perf_counter()
            client.submit(prc_sweep.run_batch, str(BINARY), str(sweep), [0], pure=False).result()
            one.append(time.perf_counter() - t)
        w0 = float(rows(tmp / "j1" / "sweep.csv")[0]["wall_s"])
    finally:
        client.close()
        cluster.close()
    mc = statistics.median(ct)
    print(f"LocalCluster(2 workers) start: {start:.2f} s")
    print(f"200 runs on the cluster (8 tasks of 25, bundle shipped): median {mc:.2f} s "
          f"(all: {', '.join(f'{t:.2f}' for t in ct)}); {m1 / mc:.2f}x the 1-job sweep")
    print(f"per-task overhead inside the task (process start, sweep + system load, CSV): "
          f"median {statistics.median(over) * 1e3:.0f} ms")
    print(f"one task of one run, submit to result: median {statistics.median(one) * 1e3:.0f} ms "
          f"(the run itself: ~{w0 * 1e3:.0f} ms)")


if __name__ == "__main__":
    main()
