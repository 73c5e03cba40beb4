"""python -m prc_sweep SWEEP.toml: the sweep on a Dask cluster (see the package doc)."""
import argparse
import pathlib
import sys

from .cluster import collect

ROOT = pathlib.Path(__file__).resolve().parents[2]


def main(argv=None):
    p = argparse.ArgumentParser(prog="python -m prc_sweep", description=__doc__)
    p.add_argument("sweep", help="the sweep file (TOML)")
    p.add_argument("--scheduler", help="address of a running Dask scheduler (tcp://host:8786)")
    p.add_argument("--local-workers", type=int, default=2,
                   help="without --scheduler: a LocalCluster with this many single-threaded workers")
    p.add_argument("--batch", type=int, help="runs per task (default: about 4 tasks per worker, at most 50)")
    p.add_argument("--ship", action="store_true",
                   help="send the binary, sweep, system and FMU files to the workers (no shared file system)")
    p.add_argument("--timeout", type=float, help="seconds a batch may take")
    p.add_argument("--out", help="output folder (default: results/<sweep stem>)")
    p.add_argument("--binary", default=str(ROOT / "target" / "release" / "prc-fmu"))
    a = p.parse_args(argv)
    from dask.distributed import Client, LocalCluster

    sweep = pathlib.Path(a.sweep).resolve()
    out = pathlib.Path(a.out or pathlib.Path("results") / sweep.stem)
    if a.scheduler:
        client, cluster = Client(a.scheduler), None
    else:
        cluster = LocalCluster(n_workers=a.local_workers, threads_per_worker=1,
                               processes=True, dashboard_address=None)
        client = Client(cluster)
    try:
        st = collect(client, pathlib.Path(a.binary).resolve(), sweep, out, a.batch, a.ship, a.timeout)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    tasks = st["task_seconds"]
    print(f"{st['runs']} runs in {st['batches']} tasks of up to {st['batch']} on {st['workers']} workers: "
          f"{st['seconds']:.2f} s; task time {sum(tasks):.2f} s in total")
    print(f"wrote {out / 'sweep.csv'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
