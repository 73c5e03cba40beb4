"""The driver and the worker task of a distributed sweep (Dask distributed)."""
import hashlib
import io
import json
import os
import pathlib
import subprocess
import tarfile
import tempfile
import time

TIMING_COLUMNS = ("wall_s", "load_s", "init_s", "step_s", "metrics_s")


def list_runs(binary, sweep):
    """The expansion of `sweep` by the binary (`--list-runs`): a dict with n_runs, header,
    files and runs (each with its table cells)."""
    out = subprocess.run([str(binary), "sweep", str(sweep), "--list-runs"],
                         check=True, capture_output=True, text=True)
    return json.loads(out.stdout)


def batches(runs, size):
    """Consecutive batches of at most `size` runs."""
    runs = list(runs)
    return [runs[i:i + size] for i in range(0, len(runs), size)]


def range_spec(runs):
    """`--only-runs` text of sorted runs: `0-9,12,15-20`."""
    parts, start, prev = [], None, None
    for r in runs:
        if start is None:
            start = prev = r
        elif r == prev + 1:
            prev = r
        else:
            parts.append(f"{start}-{prev}" if prev > start else f"{start}")
            start = prev = r
    if start is not None:
        parts.append(f"{start}-{prev}" if prev > start else f"{start}")
    return ",".join(parts)


def make_bundle(binary, files):
    """A tar.gz (bytes) of the binary and the files a worker needs, laid out relative to
    their common folder (so relative paths inside the sweep and system files still hold),
    and the sweep file's path inside it (files[0])."""
    files = [pathlib.Path(f).resolve() for f in files]
    root = pathlib.Path(os.path.commonpath([str(f.parent) for f in files]))
    buf = io.BytesIO()
    with tarfile.open(fileobj=buf, mode="w:gz") as tar:
        tar.add(str(pathlib.Path(binary).resolve()), arcname="bin/prc-fmu")
        for f in files:
            tar.add(str(f), arcname="tree/" + str(f.relative_to(root)))
    return buf.getvalue(), "tree/" + str(files[0].relative_to(root))


def _unpacked(bundle):
    """The folder the bundle is unpacked into on this host (once per content hash)."""
    digest = hashlib.sha256(bundle).hexdigest()[:16]
    base = pathlib.Path(tempfile.gettempdir()) / "prc_sweep"
    dest = base / digest
    if not dest.is_dir():
        base.mkdir(parents=True, exist_ok=True)
        tmp = pathlib.Path(tempfile.mkdtemp(dir=base))
        with tarfile.open(fileobj=io.BytesIO(bundle), mode="r:gz") as tar:
            tar.extractall(tmp, filter="data")
        os.chmod(tmp / "bin" / "prc-fmu", 0o755)
        try:
            os.rename(tmp, dest)  # atomic: another task may have won the race
        except OSError:
            subprocess.run(["rm", "-rf", str(tmp)], check=False)
    return dest


def run_batch(binary, sweep, runs, bundle=None, timeout=None):
    """Runs `runs` with the binary on this host; returns (header, rows, period rows, seconds)
    as text lines of the batch's sweep.csv and sweep_periods.csv. With `bundle` (bytes of
    make_bundle and the sweep path inside it) the binary and files come from the bundle."""
    t0 = time.perf_counter()
    if bundle is not None:
        data, rel = bundle
        dest = _unpacked(data)
        binary, sweep = dest / "bin" / "prc-fmu", dest / rel
    with tempfile.TemporaryDirectory(prefix="prc-sweep-") as out:
        cmd = [str(binary), "sweep", str(sweep), "--only-runs", range_spec(runs),
               "--jobs", "1", "--quiet", "--no-plot", "--out", out]
        subprocess.run(cmd, check=True, capture_output=True, timeout=timeout)
        table = pathlib.Path(out, "sweep.csv").read_text().splitlines()
        periods = pathlib.Path(out, "sweep_periods.csv").read_text().splitlines()
    return table[0], table[1:], periods[1:], time.perf_counter() - t0


def _error_row(info, run, message):
    """A table row for a run whose batch failed as a whole (timeout, crash)."""
    n_metrics = 2 * len(info["outputs"])
    msg = message.replace("\n", " | ")
    if any(c in msg for c in ',"'):
        msg = '"' + msg.replace('"', '""') + '"'
    cells = [str(run)] + info["runs"][run]["cells"] + [""] * n_metrics + ["0", msg]
    return ",".join(cells + [""] * len(TIMING_COLUMNS))


def collect(client, binary, sweep, out, batch=None, ship=False, timeout=None):
    """Runs the sweep on the Dask `client`'s workers and writes out/sweep.csv and
    out/sweep_periods.csv (and sweep.png through the binary). Returns a dict of
    statistics (runs, batches, seconds, per-task overhead)."""
    import sys

    import cloudpickle
    # Workers need not have this package installed: its functions travel by value.
    cloudpickle.register_pickle_by_value(sys.modules[__name__])
    t0 = time.perf_counter()
    info = list_runs(binary, sweep)
    n = info["n_runs"]
    workers = max(1, len(client.scheduler_info()["workers"]))
    size = batch or max(1, min(50, -(-n // (4 * workers))))
    parts = batches(range(n), size)
    bundle = None
    if ship:
        data, rel = make_bundle(binary, info["files"])
        bundle = (client.scatter(data, broadcast=True), rel)
    futures = [client.submit(_task, str(binary), str(sweep), b, bundle, timeout, pure=False)
               for b in parts]
    results = client.gather(futures)
    header = info["header"]
    rows, periods, task_s = [], [], []
    for b, res in zip(parts, results):
        if isinstance(res, str):  # the batch failed as a whole
            rows += [_error_row(info, r, res) for r in b]
            continue
        head, r, p, secs = res
        if head.split(",") != header:
            raise RuntimeError(f"batch {b[0]}-{b[-1]}: unexpected header {head}")
        rows += r
        periods += p
        task_s.append(secs)
    out = pathlib.Path(out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "sweep.csv").write_text(",".join(header) + "\n" + "".join(x + "\n" for x in rows))
    (out / "sweep_periods.csv").write_text(
        "run,output,period,rms\n" + "".join(x + "\n" for x in periods))
    subprocess.run([str(binary), "sweep", str(sweep), "--plot-table", str(out / "sweep.csv")],
                   check=False, capture_output=True)
    return {"runs": n, "batches": len(parts), "batch": size, "workers": workers,
            "seconds": time.perf_counter() - t0, "task_seconds": task_s}


def _task(binary, sweep, runs, bundle, timeout):
    # A failure of the batch as a whole is a result (its runs get error rows).
    try:
        return run_batch(binary, sweep, runs, bundle, timeout)
    except subprocess.TimeoutExpired:
        return f"timed out: the batch of runs {runs[0]}-{runs[-1]} took longer than {timeout} s"
    except subprocess.CalledProcessError as e:
        err = (e.stderr or b"").decode(errors="replace").strip().splitlines()
        return f"the worker's prc-fmu failed (status {e.returncode}): {' | '.join(err[-3:])}"
