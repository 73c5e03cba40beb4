"""prc_sweep: run a `prc-fmu sweep` file on a Dask cluster.

The Rust binary does everything that decides a number: it expands the sweep file
(`prc-fmu sweep FILE --list-runs`) and runs batches of runs on the workers
(`prc-fmu sweep FILE --only-runs a-b --out DIR`); this package only cuts the runs into
batches, sends them to the workers and concatenates the batches' tables in run order. So
the table equals the local sweep's, run for run (the timing columns aside).

    python -m prc_sweep SWEEP.toml [--scheduler tcp://host:8786 | --local-workers N]
                        [--batch B] [--ship] [--out DIR] [--binary target/release/prc-fmu]

See docs/sweeps.md.
"""

from .cluster import batches, collect, list_runs, range_spec, run_batch  # noqa: F401
