"""The distributed sweep (python/prc_sweep on a Dask LocalCluster) gives the same table as
the local `prc-fmu sweep`, run for run (timing columns aside), with the binary, the sweep,
the system and the FMUs shipped to the workers as a bundle."""
import csv
import io
import pathlib
import shutil
import subprocess
import sys
import tempfile

import pytest

from conftest import ROOT, fmu_path

sys.path.insert(0, str(ROOT / "python"))
import prc_sweep  # noqa: E402
from prc_sweep.cluster import TIMING_COLUMNS  # noqa: E402

BINARY = ROOT / "target" / "release" / "prc-fmu"

SWEEP = """
system = "arm_prc.toml"
stop = 60.0
[set]
"ArmPlant.noise_std" = 0.1
[axes]
"PrcController.rob" = [1e3, 1e5]
"ArmPlant.dead_time" = [0.0, 0.02]      # 0.02 s diverges
"PrcController.Np" = [20, 0]            # 0 is refused at initialization: an error row
[monte_carlo]
runs = 2
seed = 11
"ArmPlant.noise_seed" = { uniform = [1, 1000] }
"""


def table(path):
    rows = list(csv.reader(io.StringIO(pathlib.Path(path).read_text())))
    keep = [i for i, h in enumerate(rows[0]) if h not in TIMING_COLUMNS]
    return [[r[i] for i in keep] for r in rows]


@pytest.fixture(scope="module")
def tree(tmp_path_factory):
    """A copy of the layout systems/ + target/fmu/ (relative FMU paths, as in the repo)."""
    if not BINARY.exists():
        pytest.fail(f"{BINARY} is missing: run `cargo run --release -- package` first")
    t = tmp_path_factory.mktemp("tree")
    (t / "systems").mkdir()
    (t / "target" / "fmu").mkdir(parents=True)
    shutil.copy(ROOT / "systems" / "arm_prc.toml", t / "systems")
    for m in ("ArmPlant", "PrcController"):
        shutil.copy(fmu_path(m), t / "target" / "fmu")
    (t / "systems" / "s.toml").write_text(SWEEP)
    return t


@pytest.fixture
def worker_tmp(tmp_path, monkeypatch):
    """The temporary folder of the cluster's workers (and of this process), inside the test's
    own: the workers keep the bundle unpacked there for later batches (prc_sweep/<hash>)
    and dask its dask-scratch-space, neither of which a test may leave in the system's."""
    d = tmp_path / "worker-tmp"
    d.mkdir()
    monkeypatch.setenv("TMPDIR", str(d))               # worker processes started from here
    monkeypatch.setattr(tempfile, "tempdir", str(d))   # workers in this process, dask's scratch
    return d


def test_range_spec_and_batches():
    assert prc_sweep.range_spec([0, 1, 2, 5, 7, 8]) == "0-2,5,7-8"
    assert prc_sweep.batches(range(7), 3) == [[0, 1, 2], [3, 4, 5], [6]]


def test_cluster_table_equals_the_local_sweep(tree, tmp_path, worker_tmp):
    from dask.distributed import Client, LocalCluster

    sweep = tree / "systems" / "s.toml"
    local = tmp_path / "local"
    subprocess.run([str(BINARY), "sweep", str(sweep), "--jobs", "2", "--quiet", "--out", str(local)],
                   check=True)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        st = prc_sweep.collect(client, BINARY, sweep, tmp_path / "dist", batch=3, ship=True)
    assert st["runs"] == 16 and st["batches"] == 6
    # The bundle was shipped: the workers ran the binary they unpacked.
    assert list((worker_tmp / "prc_sweep").glob("*/bin/prc-fmu"))
    a, b = table(local / "sweep.csv"), table(tmp_path / "dist" / "sweep.csv")
    assert len(a) == 17
    assert a == b
    assert (local / "sweep_periods.csv").read_text() == (tmp_path / "dist" / "sweep_periods.csv").read_text()
    assert (tmp_path / "dist" / "sweep.png").is_file()
    head = a[0]
    err, div, np_ = head.index("error"), head.index("diverged"), head.index("PrcController.Np")
    assert all(("Np = 0" in r[err]) == (r[np_] == "0") for r in a[1:])
    assert sum(r[div] == "1" for r in a[1:]) == 4


def test_a_failed_batch_becomes_error_rows(tree, tmp_path, worker_tmp):
    from dask.distributed import Client, LocalCluster

    sweep = tree / "systems" / "s.toml"
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        prc_sweep.collect(client, BINARY, sweep, tmp_path / "t", batch=8, timeout=1e-3)
    rows = table(tmp_path / "t" / "sweep.csv")
    assert len(rows) == 17
    local = table_from_list(sweep)
    for r, want in zip(rows[1:], local):
        assert r[:1 + len(want)] == [r[0]] + want
        assert r[rows[0].index("error")].startswith("timed out")


def table_from_list(sweep):
    info = prc_sweep.list_runs(BINARY, sweep)
    return [run["cells"] for run in info["runs"]]
