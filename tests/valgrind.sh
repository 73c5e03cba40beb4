#!/usr/bin/env bash
# Leak check of both packaged FMUs under valgrind memcheck: the fmu-leakcheck driver
# (fmu-conformance/src/bin/fmu-leakcheck.rs) loads target/release/libarmplant.so and
# libprccontroller.so, runs instantiate -> full closed loop -> FMU states -> reset ->
# refused calls -> terminate -> free (also an instance freed in state Error), and
# valgrind fails the run on any definitely lost byte or memory error; then the same for a
# generated pair run by the cosim master.
# Usage: bash tests/valgrind.sh [steps]     (after `cargo run --release -- package`)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

if ! command -v valgrind >/dev/null; then
    echo "valgrind is not installed (apt-get install valgrind; .ci/run installs it)" >&2
    exit 1
fi
for so in target/release/libarmplant.so target/release/libprccontroller.so; do
    if [ ! -f "$so" ]; then
        echo "$so is missing: run \`cargo run --release -- package\` first" >&2
        exit 1
    fi
done
cargo build --release -q -p fmu-conformance --bin fmu-leakcheck

log=$(mktemp)
gen=$(mktemp -d)
trap 'rm -f "$log"; rm -rf "$gen"' EXIT

# memcheck WHAT VALGRIND-OPTIONS... -- COMMAND...: valgrind's summary lines, the whole log
# and exit status on failure.
memcheck() {
    local what=$1
    shift
    local opts=()
    while [ "$1" != "--" ]; do opts+=("$1"); shift; done
    shift
    local status=0
    valgrind "${opts[@]}" --error-exitcode=1 --num-callers=30 --log-file="$log" "$@" >/dev/null || status=$?
    grep -E "definitely lost|ERROR SUMMARY" "$log" | sed "s/^==[0-9]*== */valgrind ($what): /"
    if [ "$status" -ne 0 ]; then
        cat "$log"
        echo "valgrind memcheck of $what failed (exit $status)" >&2
        exit "$status"
    fi
}

# The libraries stay loaded until the process ends (no dlclose), so valgrind can name
# the FMUs' functions and what their Rust runtime keeps in statics counts as reachable
# (see README, Reliability).
FMU_LEAKCHECK_KEEP_LOADED=1 memcheck "shipped FMUs" --leak-check=full --errors-for-leak-kinds=definite \
    -- target/release/fmu-leakcheck "${1:-400}"
echo "valgrind memcheck: no definitely lost bytes, no memory errors"

# A generated FMU pair (prc-fmu generate, docs/own-plant.md): the 2x3 wide plant and its
# controller in closed loop through the cosim master, which unloads the libraries
# (dlclose): the variable table a generated FMU builds at fmi2Instantiate is freed then
# by the library's destructor (fmi2_slave::kept), so definitely lost bytes count here too.
cargo build --release -q -p prc-fmu -p cosim --bins
target/release/prc-fmu generate --model models/examples/wide2x3.toml --name VgWide --out "$gen" >/dev/null
memcheck "generated VgWide pair" --leak-check=full --errors-for-leak-kinds=definite \
    -- target/release/cosim run "$gen/VgWide.ssp" --stop-time 5 --plot none --out "$gen/run"
echo "valgrind memcheck of a generated FMU pair (unloaded by the host): no definitely lost bytes, no memory errors"
