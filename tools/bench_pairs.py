#!/usr/bin/env python3
"""Pairs Google Benchmark results BM_rotkit_<op> / BM_eigen_<op> and prints the
time ratios, with the spread over repetitions and the accuracy counters.

    bench_representations --benchmark_repetitions=10 --benchmark_enable_random_interleaving=true \
        --benchmark_report_aggregates_only=true --benchmark_format=json > r.json

Medians over the repetitions; interleaving keeps machine drift from landing
on one side of a pair.
    tools/bench_pairs.py r.json
"""
import json
import re
import sys


def main(path):
    data = json.load(open(path))
    rows = {}
    for b in data["benchmarks"]:
        m = re.match(r"BM_(rotkit|eigen)_(.*)$", b.get("run_name", b["name"]))
        if not m or b.get("aggregate_name") not in ("median", "stddev"):
            continue
        lib, op = m.groups()
        err = b.get("max_err_rad", b.get("max_err"))
        rows.setdefault(op, {})[(lib, b["aggregate_name"])] = (b["cpu_time"], err)
    print(f"| operation | rotkit ns (median ± sd) | Eigen ns | ratio | max error rotkit / Eigen |")
    print(f"|---|---|---|---|---|")
    for op, d in rows.items():
        r, e = d.get(("rotkit", "median")), d.get(("eigen", "median"))
        rs = d.get(("rotkit", "stddev"), (0, None))[0]
        if r and e:
            es = d.get(("eigen", "stddev"), (0, None))[0]
            acc = f"{r[1]:.2g} / {e[1]:.2g}" if r[1] is not None and e[1] is not None else ""
            print(f"| {op} | {r[0]:.2f} ± {rs:.2f} | {e[0]:.2f} ± {es:.2f} | {r[0] / e[0]:.2f} | {acc} |")
        elif r:
            print(f"| {op} | {r[0]:.2f} ± {rs:.2f} | — | — | |")


if __name__ == "__main__":
    main(sys.argv[1])
