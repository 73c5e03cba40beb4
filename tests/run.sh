#!/usr/bin/env bash
# Every test of prc-fmu: Rust (fmt, clippy, unit and integration tests) and Python (fmpy).
# The whole run has a temporary folder of its own (TMPDIR, a fresh folder in the caller's
# TMPDIR or /tmp; pytest's basetemp inside it): the run fails, listing them, if the tests
# leave anything there, and removes the folder when they pass (a failed run keeps it).
# Usage: bash tests/run.sh        (from anywhere; needs cargo, python3 and, on the first
#                                  run, network access to crates.io / PyPI; no C library
#                                  beyond a stock Rust machine's: no libclang)
set -euo pipefail

# Made before the cd, so that a relative TMPDIR means what the caller meant; absolute,
# as the tests run in other folders.
run_tmp=$(mktemp -d "${TMPDIR:-/tmp}/prc-fmu-tests.XXXXXX")
run_tmp=$(cd "$run_tmp" && pwd)
export TMPDIR=$run_tmp
trap '[ ! -d "$run_tmp" ] || echo "tests/run.sh failed; its temporary folder is kept: $run_tmp" >&2' EXIT

cd "$(dirname "${BASH_SOURCE[0]}")/.."

step() { printf '\n== %s\n' "$*"; }

step "cargo fmt --check"
cargo fmt --all -- --check

step "cargo clippy (all targets, warnings are errors)"
cargo clippy --workspace --all-targets --release -- -D warnings

step "package the FMUs into target/fmu (the Rust FMI tests load these binaries); build every binary (cosim, prc-fmu: the Python tests run them)"
cargo run --release -- package
cargo build --release --workspace --bins

step "cargo test (release profile: the numerics run as shipped; includes the fmu-conformance misuse, call-sequence, concurrency and FMU-state suites on the packaged binaries)"
cargo test --workspace --release

step "valgrind memcheck of both FMUs (tests/valgrind.sh)"
if command -v valgrind >/dev/null; then
    bash tests/valgrind.sh
elif [ -n "${CI:-}" ]; then
    echo "valgrind is missing on CI (.ci/run installs it)" >&2
    exit 1
else
    echo "valgrind not installed: leak check skipped (apt-get install valgrind)"
fi

step "Python venv with the pinned test requirements (tests/.venv)"
venv=tests/.venv
stamp=$venv/.requirements.sha256
want=$(sha256sum tests/requirements.txt | cut -d' ' -f1)
if [ ! -x "$venv/bin/python" ] || [ "$(cat "$stamp" 2>/dev/null)" != "$want" ]; then
    rm -rf "$venv"
    python3 -m venv "$venv"
    "$venv/bin/python" -m pip install --quiet --disable-pip-version-check -r tests/requirements.txt
    echo "$want" > "$stamp"
fi

step "pytest"
"$venv/bin/python" -m pytest tests -q -p no:cacheprovider --basetemp "$run_tmp/pytest"

step "nothing left in the temporary folder"
# pytest's own folders (tmp_path) are pytest's to keep; anything else a test (or a process
# it started) made and did not remove.
rm -rf "$run_tmp/pytest"
if [ -n "$(ls -A "$run_tmp")" ]; then
    echo "the tests left these in their temporary folder $run_tmp:" >&2
    find "$run_tmp" -mindepth 1 -maxdepth 2 | sort | sed "s|^$run_tmp/|  |" >&2
    exit 1
fi
rmdir "$run_tmp"

step "all tests passed"
