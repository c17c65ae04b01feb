#!/usr/bin/env python3
"""Summarises bench_diagnose's cross-model runs (docs/discrepancy.md "Across models").

usage: tools/diagnose/cross_summary.py BENCH.json|BENCH.txt [...]

Reads the Google Benchmark output of `bench_diagnose --benchmark_filter=cross/` (its JSON file,
or its console text, e.g. of a run stopped before the end) and prints, per
direction and over all of them, the goal's measures: no effect named on a clean case; among the
single-effect cases, how many are observable (the hidden effect, fitted on the base, passes the
rules) and how many of those are named exactly; the median held-out gap closed above the oracle;
the fitted magnitudes within the same-model tolerance and the truth inside the magnitude range
the diagnosis states, and which fits are outside the tolerance; and the pairs. Then one Markdown row per
run. Exit 2 with one line for a file that is not such output.
"""
import json
import statistics
import sys


COUNTERS = ("exact", "observable", "within_tol", "rel_error", "gap_closed", "before_mm", "after_mm", "oracle_mm", "named")
# Counters of later builds; a run without them reads as unknown.
OPTIONAL = ("in_range", "range_low", "range_high", "truth_factor")


def number(text):
    """A console counter: 7.51485m is milli, 1.2k kilo; nan stays nan."""
    scale = {"m": 1e-3, "u": 1e-6, "k": 1e3}.get(text[-1:], 1.0)
    return float(text[:-1] if text[-1:] in "muk" and text[:-1] else text) * scale


def load_console(p, text):
    runs = []
    for line in text.splitlines():
        if not line.startswith("cross/"):
            continue
        name, rest = line.split(None, 1)
        counters, _, label = rest.partition(" none | ") if " none | " in rest else rest.rpartition(" | ")
        fields = dict(kv.split("=", 1) for kv in counters.split() if "=" in kv)
        if not all(k in fields for k in COUNTERS):
            continue
        parts = name.split("/")
        named = "none" if " none | " in rest else counters.split()[-1]
        runs.append({"direction": parts[1], "case": parts[2], "seed": parts[3].split(":")[1],
                     "label": named + " | " + label, "wall_s": float(rest.split()[0]),
                     **{k: number(fields[k]) for k in COUNTERS},
                     **{k: number(fields[k]) if k in fields else None for k in OPTIONAL}})
    return runs


def load(paths):
    runs = []
    for p in paths:
        try:
            with open(p) as f:
                text = f.read()
        except OSError as e:
            sys.stderr.write(f"{p}: cannot be read: {e}\n")
            sys.exit(2)
        if not text.lstrip().startswith("{"):
            runs += load_console(p, text)
            continue
        try:
            data = json.loads(text)
        except ValueError as e:
            sys.stderr.write(f"{p}: not a Google Benchmark JSON file: {e}\n")
            sys.exit(2)
        for b in data.get("benchmarks", []):
            name = b.get("name", "")
            if not name.startswith("cross/") or b.get("error_occurred"):
                continue
            parts = name.split("/")
            runs.append({"direction": parts[1], "case": parts[2], "seed": parts[3].split(":")[1],
                         "label": b.get("label", ""), "wall_s": b.get("real_time", 0.0),
                         **{k: b.get(k) for k in COUNTERS + OPTIONAL}})
    return runs


def pct(a, b):
    return f"{a}/{b}" + (f" ({100.0 * a / b:.0f} %)" if b else "")


def summary(runs, title):
    clean = [r for r in runs if r["case"] == "clean"]
    pairs = [r for r in runs if "+" in r["case"]]
    single = [r for r in runs if r not in clean and r not in pairs]
    obs = [r for r in single if r["observable"]]
    exact_obs = [r for r in obs if r["exact"]]
    gaps = [r["gap_closed"] for r in obs if r["gap_closed"] is not None and r["gap_closed"] == r["gap_closed"]]
    tol = [r for r in exact_obs if r["within_tol"]]
    print(f"{title}:")
    print(f"  clean: effects named on {sum(1 for r in clean if r['named'])} of {len(clean)}")
    print(f"  single effects: observable {pct(len(obs), len(single))}; named exactly among them {pct(len(exact_obs), len(obs))}; "
          f"exactly over all {pct(sum(1 for r in single if r['exact']), len(single))}")
    if gaps:
        print(f"  gap closed above the oracle (observable): median {100 * statistics.median(gaps):.0f} %, "
              f"min {100 * min(gaps):.0f} %, max {100 * max(gaps):.0f} %")
    print(f"  fitted within the same-model tolerance (named exactly): {pct(len(tol), len(exact_obs))}")
    outside = [r for r in exact_obs if not r["within_tol"]]
    several = len({r["direction"] for r in runs}) > 1
    if outside:
        print("  outside the tolerance: " + ", ".join(
            f"{r['case']} seed {r['seed']}" + (f" ({r['direction']})" if several else "")
            + ("" if r["rel_error"] is None or r["rel_error"] != r["rel_error"] else f" {100 * r['rel_error']:.0f} %")
            for r in outside))
    ranged = [r for r in exact_obs if r.get("in_range") is not None]
    if ranged:
        inside = [r for r in ranged if r["in_range"]]
        widths = [r["range_high"] / r["range_low"] for r in ranged if r["range_low"]]
        print(f"  the truth inside the stated magnitude range (named exactly): {pct(len(inside), len(ranged))}"
              + (f"; range high/low median {statistics.median(widths):.2f}" if widths else ""))
    print(f"  pairs: named exactly {pct(sum(1 for r in pairs if r['exact']), len(pairs))}; "
          f"observable (each effect significant in some round) {pct(sum(1 for r in pairs if r['observable']), len(pairs))}; "
          f"named exactly among those {pct(sum(1 for r in pairs if r['observable'] and r['exact']), sum(1 for r in pairs if r['observable']))}")
    not_obs = sorted({r['case'] for r in single if not r['observable']})
    if not_obs:
        print(f"  not observable in some seed: {', '.join(not_obs)}")


def main():
    if len(sys.argv) < 2:
        sys.stderr.write("usage: cross_summary.py BENCH.json [BENCH.json ...]\n")
        sys.exit(2)
    runs = load(sys.argv[1:])
    for d in sorted({r["direction"] for r in runs}):
        summary([r for r in runs if r["direction"] == d], d)
    directions = len({r["direction"] for r in runs})
    if directions > 1:
        summary(runs, "both directions" if directions == 2 else f"all {directions} directions")
    print()
    print("| direction | case | seed | named | observable | exact | rel. error | range (truth) × fitted | before → after (oracle) [mm] | gap closed |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for r in runs:
        named = r["label"].split(" | ")[0]
        rel = "–" if r["rel_error"] is None or r["rel_error"] != r["rel_error"] else f"{100 * r['rel_error']:.0f} %"
        rng = ("–" if r.get("range_low") is None or r["range_low"] != r["range_low"]
               else f"{r['range_low']:.2f}–{r['range_high']:.2f} ({r['truth_factor']:.2f}{'' if r['in_range'] else ', outside'})")
        gap = "–" if r["gap_closed"] is None or r["gap_closed"] != r["gap_closed"] else f"{100 * r['gap_closed']:.0f} %"
        print(f"| {r['direction']} | {r['case']} | {r['seed']} | {named} | {'yes' if r['observable'] else 'no'} | "
              f"{'yes' if r['exact'] else 'no'} | {rel} | {rng} | {r['before_mm']:.2f} → {r['after_mm']:.2f} ({r['oracle_mm']:.2f}) | {gap} |")


if __name__ == "__main__":
    main()
