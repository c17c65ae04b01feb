#!/usr/bin/env python3
"""The figure of `clothmpc sim-vs-real`: simulated against real tracking error per run.

usage: sim_vs_real_plot.py OUT_DIR

Reads OUT_DIR/report.csv (written by clothmpc sim-vs-real) and writes OUT_DIR/report.png
atomically (a temporary file in OUT_DIR, then rename). Left: the simulated run's tracking error
against the real run's, one point per run (numbered as on the right), with the diagonal and
the band |sim - real| <= 1 cm shaded. Right: per run, the real and the simulated error side
by side with the decomposition's (a) MPC, (b) robot and (c) cloth + vision parts of each
(RMSE, mean of the corners) and the constant part of the total (the norm of its mean). Hollow
markers on the left: the simulated error with its vision moved after the fact by the real
vision's constant offset (sim_error_with_real_seen_offset_m), joined to the simulated point.

Exit status: 0 ok, 2 bad input, 3 numpy or matplotlib cannot be imported.
"""
import argparse
import csv
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from atomic_io import save_atomically  # noqa: E402

EXIT_MISSING_MODULE = 3
BAND_M = 0.01


def short_name(run):
    """cl8 (07-14) for session_2021_07_14/cl8_traj10_ts20_hp25_feedback_w20 (dist: DistVision)."""
    session, _, experiment = run.partition("/")
    date = session.replace("session_", "")[5:].replace("_", "-")
    tag = " dist" if "Dist" in experiment else ""
    return f"{experiment.split('_')[0]}{tag} ({date})"


def number(text):
    return float(text) if text not in ("", "nan") else float("nan")


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("out_dir")
    args = ap.parse_args(argv)
    try:
        import numpy as np
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as e:
        print(f"sim_vs_real_plot.py: {sys.executable} cannot import {e.name} "
              "(Debian: apt-get install python3-numpy python3-matplotlib)", file=sys.stderr)
        return EXIT_MISSING_MODULE

    path = os.path.join(args.out_dir, "report.csv")
    try:
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
        for r in rows:
            for key in ("real_error_m", "sim_error_m", "sim_error_with_real_seen_offset_m"):
                r[key] = number(r[key])
    except (OSError, KeyError, ValueError) as e:
        print(f"sim_vs_real_plot.py: {path}: {e}", file=sys.stderr)
        return 2
    if not rows:
        print(f"sim_vs_real_plot.py: {path}: no runs", file=sys.stderr)
        return 2

    cm = 100.0
    real = np.array([r["real_error_m"] for r in rows]) * cm
    sim = np.array([r["sim_error_m"] for r in rows]) * cm
    moved = np.array([r["sim_error_with_real_seen_offset_m"] for r in rows]) * cm
    names = [short_name(r["run"]) for r in rows]
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(14, 5.6), gridspec_kw={"width_ratios": [1, 1.6]})

    finite = np.isfinite(real) & np.isfinite(sim)
    top = max(np.nanmax(real[finite]) if finite.any() else 1.0, np.nanmax(sim[finite]) if finite.any() else 1.0,
              np.nanmax(moved) if np.isfinite(moved).any() else 1.0) * 1.15
    line = np.array([0.0, top])
    ax.fill_between(line, line - BAND_M * cm, line + BAND_M * cm, color="tab:green", alpha=0.15,
                    label="|sim - real| <= 1 cm")
    ax.plot(line, line, "k--", lw=1.0, label="sim = real")
    inside = finite & (np.abs(sim - real) <= BAND_M * cm)
    ax.scatter(real[inside], sim[inside], color="tab:green", zorder=3, label="within 1 cm")
    ax.scatter(real[finite & ~inside], sim[finite & ~inside], color="tab:red", zorder=3, label="outside")
    shown = finite & np.isfinite(moved)
    for x, y0, y1 in zip(real[shown], sim[shown], moved[shown]):
        ax.plot([x, x], [y0, y1], color="0.5", lw=0.8, zorder=2)
    ax.scatter(real[shown], moved[shown], facecolors="none", edgecolors="tab:blue", zorder=3,
               label="sim + the real vision's constant offset (after the fact)")
    for i, (x, y, ok) in enumerate(zip(real, sim, finite)):
        if ok:  # numbered as the runs of the right panel: names would overlap here
            ax.annotate(str(i + 1), (x, y), textcoords="offset points", xytext=(4, 3), fontsize=8)
    ax.set_xlim(0, top)
    ax.set_ylim(0, top)
    ax.set_aspect("equal")
    ax.set_xlabel("real run: tracking error [cm]")
    ax.set_ylabel("simulated run: tracking error [cm]")
    ax.set_title("tracking error (KPI1 on the vision) per run", fontsize=10)
    ax.grid(True, lw=0.3)
    ax.legend(fontsize=8, loc="upper left")

    x = np.arange(len(rows))
    w = 0.38
    parts = (("a_mpc_m", "(a) MPC", "tab:blue"), ("b_robot_m", "(b) robot", "tab:purple"),
             ("c_cloth_vision_m", "(c) cloth + vision", "tab:orange"),
             ("d_bias_m", "(d) bias: the constant part of ref - vis", "k"))
    for side, dx, hatch in (("real", -w / 2, ""), ("sim", w / 2, "//")):
        total = np.array([r[f"{side}_error_m"] for r in rows]) * cm
        bx.bar(x + dx, total, w, color="0.85", edgecolor="0.3", hatch=hatch,
               label=f"{side}: (d) total" if side == "real" else "sim: (d) total (hatched)")
        for k, (key, label, colour) in enumerate(parts):
            v = np.array([number(r[f"{side}_{key}"]) for r in rows]) * cm
            bx.plot(x + dx + (k - 1.5) * w / 5, v, linestyle="none", marker=("o", "s", "^", "x")[k], ms=5,
                    color=colour, markeredgecolor="k" if side == "sim" else colour,
                    label=label if side == "real" else None)
    bx.set_xticks(x)
    bx.set_xticklabels([f"{i + 1}: {n}" for i, n in enumerate(names)], rotation=30, ha="right", fontsize=8)
    bx.set_ylabel("RMSE [cm]")
    bx.set_title("per run: real (left bar) and simulated (right, hatched); markers: the parts", fontsize=10)
    bx.grid(True, axis="y", lw=0.3)
    bx.legend(fontsize=8, loc="upper right")
    fig.suptitle("Does the simulated scheme predict the real one? (clothmpc sim-vs-real)", fontsize=11)
    fig.tight_layout()
    save_atomically(lambda f: fig.savefig(f, format="png", dpi=150), os.path.join(args.out_dir, "report.png"))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
