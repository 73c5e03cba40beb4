#!/usr/bin/env bash
# Every test of prc-fmu: Rust (fmt, clippy, unit and integration tests) and Python (fmpy).
# Usage: bash tests/run.sh        (from anywhere; needs cargo, python3 and, on the first
#                                  run, network access to crates.io / PyPI; no C library
#                                  beyond a stock Rust machine's: no libclang)
set -euo pipefail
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
"$venv/bin/python" -m pytest tests -q -p no:cacheprovider

step "all tests passed"
