#!/usr/bin/env bash
# Leak check under valgrind memcheck. The fmu-leakcheck driver
# (fmu-conformance/src/bin/fmu-leakcheck.rs) loads target/release/libarmplant.so and
# libprccontroller.so, runs instantiate -> full closed loop -> FMU states -> reset ->
# refused calls -> terminate -> free (also an instance freed in state Error), and
# valgrind fails the run on any definitely lost byte or memory error; then the same
# driver on a generated Arm pair, and a generated 2x3 pair run by the cosim master.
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

# Generated FMU pairs (prc-fmu generate, docs/own-plant.md). The libraries are unloaded
# (dlclose) here: the variable table a generated FMU builds at fmi2Instantiate is freed
# then by the library's destructor (fmi2_slave::kept), so definitely lost bytes count.
# --keep-debuginfo names the functions of the unloaded libraries. One block is
# suppressed, by (mangled) name: the 1 KiB stdout buffer that the Rust runtime inside a library
# allocates once (clarabel's default print target calls std::io::stdout() when the
# controller builds its QP solver) and that no library can free at unload; the shipped
# controller has it too (reachable there, as the check above keeps the library loaded).
supp="$gen/rust-stdout.supp"
cat > "$supp" <<'SUPP'
{
   rust-runtime-stdout-buffer-of-an-unloaded-library
   Memcheck:Leak
   match-leak-kinds: definite
   fun:malloc
   ...
   fun:_RNvNtNtCs*_3std2io5stdio6stdout
}
SUPP
gen_opts=(--leak-check=full --errors-for-leak-kinds=definite --keep-debuginfo=yes --suppressions="$supp")
cargo build --release -q -p prc-fmu -p cosim --bins
target/release/prc-fmu generate --model models/arm.toml --reference models/arm_period.csv \
    --name VgArm --out "$gen" >/dev/null
target/release/prc-fmu generate --model models/examples/wide2x3.toml --name VgWide --out "$gen" >/dev/null

# The arm's tables as a generated pair, through the same driver paths as the shipped one.
memcheck "generated VgArm pair" "${gen_opts[@]}" \
    -- target/release/fmu-leakcheck "${1:-400}" "$gen/VgArmPlant.fmu" "$gen/VgArmController.fmu"

# The 2x3 wide plant and its controller in closed loop through the cosim master.
memcheck "generated VgWide pair" "${gen_opts[@]}" \
    -- target/release/cosim run "$gen/VgWide.ssp" --stop-time 5 --plot none --out "$gen/run"
echo "valgrind memcheck of two generated FMU pairs (unloaded by the host): no definitely lost bytes, no memory errors"
