#!/usr/bin/env python3
"""The paper's Fig. 3_qaDu_RMSE from `clothmpc learn controller --all`'s report.csv: KPI1 of the
24 learned controllers, grouped by weight structure and reward (W1..W3 x RwdE/RwdET), one bar
per Q mode and penalty (Qk/Qa x u/du), ours beside the authors' (LearntCtrl_Data.csv columns of
the report). Writes controller_structures.{png,pdf,json} atomically into the folder or --out.

The JSON holds every plotted value and the paper's three claims checked in each group, on ours
and on the authors' numbers: Qk+du is the best of the four, both Qa are worse than both Qk,
Qa+u is the worst.

Exit status: 0 ok, 2 bad input (one line on stderr, nothing written), 3 numpy/matplotlib missing.
"""

import argparse
import csv
import io
import json
import math
import os
import sys

from atomic_io import save_atomically

BAD_INPUT, MISSING_MODULE = 2, 3
VARIANTS = [("constant", "u", "Qk + u"), ("constant", "du", "Qk + Δu"),
            ("adaptive", "u", "Qa + u"), ("adaptive", "du", "Qa + Δu")]
NEEDED = ["config", "structure", "reward", "q_mode", "penalty", "kpi1_mm", "authors_kpi1_mm"]


def fail(message):
    print(message, file=sys.stderr)
    sys.exit(BAD_INPUT)


def number(text, where):
    try:
        v = float(text)
    except ValueError:
        fail(f"{where}: {text!r} is not a number")
    if not math.isfinite(v):
        fail(f"{where}: {text!r} is not finite")
    return v


def read_report(path):
    try:
        with open(path, newline="", encoding="utf-8") as f:
            rows = list(csv.DictReader(f))
    except (OSError, UnicodeDecodeError) as e:
        fail(f"{path}: cannot read ({e})")
    if not rows:
        fail(f"{path}: no rows (clothmpc learn controller --all writes one per config)")
    missing = [c for c in NEEDED if c not in rows[0]]
    if missing:
        fail(f"{path}:1: no column {missing[0]!r}; this is not a clothmpc learn controller --all report")
    groups = {}
    for line, r in enumerate(rows, start=2):
        key = (r["structure"], r["reward"])
        variant = (r["q_mode"], r["penalty"])
        if variant not in [(q, p) for q, p, _ in VARIANTS]:
            fail(f"{path}:{line}: q_mode {r['q_mode']!r} / penalty {r['penalty']!r}; allowed: constant|adaptive, u|du")
        groups.setdefault(key, {})[variant] = {
            "config": r["config"],
            "kpi1_mm": number(r["kpi1_mm"], f"{path}:{line}: kpi1_mm"),
            "authors_kpi1_mm": number(r["authors_kpi1_mm"], f"{path}:{line}: authors_kpi1_mm")
            if r["authors_kpi1_mm"] != "" else None,
        }
    return groups


def claims(cells, field):
    """The paper's three claims on one group of four, or None when a value is missing."""
    v = {k: c[field] for k, c in cells.items() if c.get(field) is not None}
    if len(v) != 4:
        return None
    qk = [v[("constant", "u")], v[("constant", "du")]]
    qa = [v[("adaptive", "u")], v[("adaptive", "du")]]
    return {
        "qk_du_best": v[("constant", "du")] == min(v.values()),
        "qa_worse_than_qk": min(qa) > max(qk),
        "qa_u_worst": v[("adaptive", "u")] == max(v.values()),
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("folder", help="the folder of clothmpc learn controller --all (its report.csv)")
    ap.add_argument("--out", help="output folder (default: the folder)")
    a = ap.parse_args()
    report = os.path.join(a.folder, "report.csv")
    if not os.path.isfile(report):
        fail(f"{a.folder}: no report.csv (clothmpc learn controller --all writes it)")
    groups = read_report(report)
    out = a.out or a.folder
    if not os.path.isdir(out):
        fail(f"--out {out}: no such directory")
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        import numpy as np
    except ImportError as e:
        print(f"controller_structures_plot.py: {e}; install python3-matplotlib and python3-numpy", file=sys.stderr)
        sys.exit(MISSING_MODULE)

    keys = sorted(groups, key=lambda k: (k[0], k[1] != "RwdE", k[1]))
    width = 0.2
    fig, ax = plt.subplots(figsize=(11, 4.5))
    colours = ["#4c72b0", "#55a868", "#c44e52", "#dd8452"]
    summary = {"format": "clothmpc-plot/1", "figure": "controller_structures", "folder": os.path.abspath(a.folder),
               "groups": []}
    for g, key in enumerate(keys):
        cells = groups[key]
        entry = {"structure": key[0], "reward": key[1], "bars": [], "claims": claims(cells, "kpi1_mm"),
                 "authors_claims": claims(cells, "authors_kpi1_mm")}
        for i, (q, p, label) in enumerate(VARIANTS):
            c = cells.get((q, p))
            x = g + (i - 1.5) * width
            if c is None:
                ax.text(x, 0, "n/a", ha="center", va="bottom", fontsize=7)
                entry["bars"].append({"variant": label, "kpi1_mm": None, "authors_kpi1_mm": None})
                continue
            ax.bar(x, c["kpi1_mm"], width * 0.9, color=colours[i], label=label if g == 0 else None)
            if c["authors_kpi1_mm"] is not None:
                ax.plot([x - width * 0.4, x + width * 0.4], [c["authors_kpi1_mm"]] * 2, color="black", lw=2,
                        label="authors" if g == 0 and i == 0 else None)
            entry["bars"].append({"variant": label, "config": c["config"], "kpi1_mm": c["kpi1_mm"],
                                  "authors_kpi1_mm": c["authors_kpi1_mm"]})
        summary["groups"].append(entry)
    held = [e["claims"] for e in summary["groups"] if e["claims"] is not None]
    summary["claims_held"] = {k: sum(1 for c in held if c[k]) for k in ("qk_du_best", "qa_worse_than_qk", "qa_u_worst")}
    summary["groups_complete"] = len(held)
    values = [b["kpi1_mm"] for e in summary["groups"] for b in e["bars"] if b["kpi1_mm"] is not None]
    values += [b["authors_kpi1_mm"] for e in summary["groups"] for b in e["bars"] if b.get("authors_kpi1_mm") is not None]
    lo, hi = min(values), max(values)
    ax.set_ylim(lo - 0.15 * (hi - lo), hi + 0.1 * (hi - lo))
    ax.set_xticks(range(len(keys)))
    ax.set_xticklabels([f"{s} {r}" for s, r in keys])
    ax.set_ylabel("KPI$_1$ [mm]")
    h = summary["claims_held"]
    n = summary["groups_complete"]
    ax.set_title("Learned controllers (paper Fig. 3_qaDu_RMSE): bars ours, black lines the authors'\n"
                 f"Qk+Δu best in {h['qk_du_best']}/{n} groups, Qa worse than Qk in {h['qa_worse_than_qk']}/{n}, "
                 f"Qa+u worst in {h['qa_u_worst']}/{n}", fontsize=10)
    ax.legend(ncol=5, fontsize=8, loc="upper left")
    ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    base = os.path.join(out, "controller_structures")
    for ext in ("png", "pdf"):
        buf = io.BytesIO()
        fig.savefig(buf, format=ext, dpi=110)
        save_atomically(lambda f, b=buf: f.write(b.getvalue()), base + "." + ext)
    text = json.dumps(summary, indent=1, ensure_ascii=False) + "\n"
    save_atomically(lambda f: f.write(text.encode("utf-8")), base + ".json")
    bars = sum(1 for e in summary["groups"] for b in e["bars"] if b["kpi1_mm"] is not None)
    print(f"controller_structures: {bars} controllers in {len(keys)} groups; "
          f"wrote {base}.png, {base}.pdf, {base}.json")


if __name__ == "__main__":
    main()
