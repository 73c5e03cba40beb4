#!/usr/bin/env bash
# The Rust master against fmpy on the same FMUs and the same 72 000-step system, in one
# command: `cosim run --stop-time 3600` (median of REPEATS runs) against the lean fmpy loop
# (bench/fmpy_lean_loop.py) and the general fmpy master (tests/fmpy_master.py); checks the
# outputs agree to 1e-12 and prints the wall times and the ratios (target: lean fmpy / Rust
# >= 20x). Usage: bash bench/cosim_vs_fmpy.sh [REPEATS] [--no-master]
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
cargo run --release -q -- package >/dev/null
cargo build --release -q -p cosim
venv=tests/.venv
if [ ! -x "$venv/bin/python" ]; then
    python3 -m venv "$venv"
    "$venv/bin/python" -m pip install --quiet -r tests/requirements.txt
fi
exec "$venv/bin/python" bench/cosim_vs_fmpy.py "$@"
