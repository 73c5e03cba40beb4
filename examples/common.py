"""Paths and small helpers shared by the examples (run them from anywhere)."""
import pathlib
import subprocess

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parent.parent
FMU_DIR = ROOT / "target" / "fmu"            # written by `cargo run --release -- package`
COSIM = ROOT / "target" / "release" / "cosim"  # `cargo build --release -p cosim`
RESULTS = ROOT / "results" / "examples"
PERIOD = 400                                 # samples per 20 s reference period at Ts = 0.05 s


def cosim(system, out, *sets, stop=None):
    """`cosim run SYSTEM --set C.v=x ...`; returns the CSV it wrote as {column: array}."""
    args = [str(COSIM), "run", str(ROOT / system), "--out", str(out), "--plot", "none"]
    for s in sets:
        args += ["--set", s]
    if stop is not None:
        args += ["--stop-time", str(stop)]
    subprocess.run(args, check=True, capture_output=True, text=True)
    return read_csv(f"{out}.csv")


def read_csv(path):
    with open(path) as f:
        header = f.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return {name: data[:, i] for i, name in enumerate(header)}


def period_rms(res, joint, period):
    """RMS tracking error of `joint` (1 or 2) over reference period `period` (0-based)."""
    sl = slice(period * PERIOD + 1, (period + 1) * PERIOD + 1)   # t in (20p, 20(p+1)]
    e = res[f"ArmPlant.y{joint}"][sl] - res[f"PrcController.r{joint}"][sl]
    return float(np.sqrt(np.mean(e ** 2)))


def savefig(fig, out_dir, name):
    out_dir = pathlib.Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / name
    fig.savefig(path, dpi=100)
    return path
