#!/usr/bin/env bash
# The Rust master against an fmpy-based Python master on the same FMUs and the same
# 72 000-step system, in one command: checks the outputs agree to 1e-12 and prints both
# wall times and their ratio. Usage: bash bench/cosim_vs_fmpy.sh [REPEATS]
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
cargo run --release -q -- package >/dev/null
venv=tests/.venv
if [ ! -x "$venv/bin/python" ]; then
    python3 -m venv "$venv"
    "$venv/bin/python" -m pip install --quiet -r tests/requirements.txt
fi
exec "$venv/bin/python" bench/cosim_vs_fmpy.py "$@"
