#!/usr/bin/env python3
"""Median time per iteration of every criterion benchmark of the last `cargo bench`
(target/criterion/*/*/new/estimates.json), and in each group the ratio of every
`baseline_*` function to the group's `fast` one. Markdown table on stdout.

Usage: python3 bench/criterion_medians.py [target-dir]
"""
import json
import pathlib
import sys

root = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "target") / "criterion"


def fmt(ns):
    if ns >= 1e6:
        return f"{ns / 1e6:.3g} ms"
    if ns >= 1e3:
        return f"{ns / 1e3:.3g} µs"
    return f"{ns:.3g} ns"


rows = {}
for est in sorted(root.glob("*/*/new/estimates.json")):
    bench = json.loads((est.parent / "benchmark.json").read_text())
    median = json.loads(est.read_text())["median"]["point_estimate"]
    rows.setdefault(bench["group_id"], {})[bench["function_id"]] = median

print("| group | function | median | ratio baseline / fast |")
print("|---|---|---|---|")
for group, funcs in rows.items():
    fast = funcs.get("fast")
    for name, med in funcs.items():
        ratio = f"{med / fast:.1f}×" if fast and name.startswith("baseline") else ""
        print(f"| {group} | {name} | {fmt(med)} | {ratio} |")
