#!/usr/bin/env python3
"""The run plot of `clothmpc report` (the paper's Fig. new_exps_err, Sec. V-F).

usage: run_report.py RUN_DIR [--corner left|right|both]

Per corner (rows) and axis x, y, z (columns): the reference, the MPC output (desired TCP)
+ offset, the actual TCP + offset, the vision lower corner and the true lower corner y (a
real run's log has none), with the disturbance windows shaded (camera blocking magenta,
pushes grey, wind blue, as the paper's figures) and the vision samples the observer rejected
(LATE, FAR, INVALID) marked.
Reads RUN_DIR/log.csv and RUN_DIR/report.json (the offsets and windows `clothmpc report`
computed, so that the definitions live in one place) and writes RUN_DIR/report.png and
RUN_DIR/report.pdf, each atomically (a temporary file in RUN_DIR, then rename).

Exit status: 0 ok, 2 bad input, 3 numpy or matplotlib cannot be imported (clothmpc report
turns that into its one-line warning).
"""
import argparse
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from atomic_io import save_atomically  # noqa: E402

EXIT_MISSING_MODULE = 3
AXES = ("x", "y", "z")
CORNERS = (("left", "L"), ("right", "R"))
SHADE = {"camera_block": ("m", 0.15, "camera blocked"), "push": ("0.5", 0.25, "push"),
         "wind": ("tab:blue", 0.08, "wind")}
# vis_outcome codes (core/sdk abi.h CLOTHMPC_FEEDBACK_*) that mean the sample was rejected.
REJECTED = {2: ("v", "LATE"), 3: ("x", "FAR"), 4: ("|", "INVALID")}


def read_log(path, np):
    with open(path) as f:
        header = f.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2, dtype=float)
    return {name: data[:, i] for i, name in enumerate(header)}


def save_figure(fig, path, fmt):
    save_atomically(lambda f: fig.savefig(f, format=fmt, dpi=150), path)


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("run_dir")
    ap.add_argument("--corner", choices=("left", "right", "both"), default="both")
    args = ap.parse_args(argv)
    try:
        import numpy as np
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.patches as mpatches
        import matplotlib.pyplot as plt
        from matplotlib.transforms import blended_transform_factory
    except ImportError as e:
        print(f"run_report.py: {sys.executable} cannot import {e.name} "
              "(Debian: apt-get install python3-numpy python3-matplotlib)", file=sys.stderr)
        return EXIT_MISSING_MODULE

    log_path = os.path.join(args.run_dir, "log.csv")
    report_path = os.path.join(args.run_dir, "report.json")
    try:
        with open(report_path) as f:
            report = json.load(f)
        log = read_log(log_path, np)
    except (OSError, ValueError) as e:
        print(f"run_report.py: {e}", file=sys.stderr)
        return 2

    t = log["t_s"]
    corners = [c for c in CORNERS if args.corner in ("both", c[0])]
    fig, axes = plt.subplots(len(corners), 3, figsize=(15, 3.6 * len(corners)), sharex=True,
                             squeeze=False)
    has_vis = "vis_xL_m" in log
    outcome = log.get("vis_outcome")
    for row, (name, suffix) in enumerate(corners):
        offset = report["offset_m"][name]
        for col, a in enumerate(AXES):
            ax = axes[row][col]
            for w in report.get("windows", []):
                colour, alpha, _ = SHADE.get(w["kind"], ("0.7", 0.2, w["kind"]))
                end = w["t_end_s"] if w["t_end_s"] is not None else t[-1]
                ax.axvspan(w["t_start_s"], min(end, t[-1]), color=colour, alpha=alpha, lw=0)
            # Wide desired TCP under the actual one: they overlap wherever the robot tracks.
            ax.plot(t, log[f"tcp_des_{a}_m"] + offset[a], color="tab:blue", lw=2.2, alpha=0.8,
                    label="MPC output (desired TCP) + offset")
            ax.plot(t, log[f"tcp_act_{a}_m"] + offset[a], color="m", lw=1.0,
                    label="actual TCP + offset")
            ax.plot(t, log[f"ref_{a}{suffix}_m"], "k--", lw=1.2, label="reference")
            if has_vis:
                vis = log[f"vis_{a}{suffix}_m"]
                ax.plot(t, vis, color="r", lw=0.9, label="vision")
            if f"y_{a}{suffix}_m" in log:  # a real run's log has no true corners
                ax.plot(t, log[f"y_{a}{suffix}_m"], color="tab:green", lw=1.0, label="true lower corner y")
            if has_vis and outcome is not None:
                bottom = blended_transform_factory(ax.transData, ax.transAxes)
                for code, (marker, label) in REJECTED.items():
                    sel = outcome == code
                    if not sel.any():
                        continue
                    finite = sel & np.isfinite(vis)
                    ax.plot(t[finite], vis[finite], linestyle="none", marker=marker, ms=5,
                            color="darkorange", label=f"rejected vision ({label})")
                    if (sel & ~finite).any():
                        ax.plot(t[sel & ~finite], np.full((sel & ~finite).sum(), 0.03), linestyle="none",
                                marker=marker, ms=5, color="darkorange", transform=bottom)
            ax.set_title(f"{name} lower corner, {a}", fontsize=10)
            ax.grid(True, lw=0.3)
            if col == 0:
                ax.set_ylabel("position [m]")
            if row == len(corners) - 1:
                ax.set_xlabel("t [s]")
    handles, labels = {}, []
    for ax in axes.flat:
        for h, lab in zip(*ax.get_legend_handles_labels()):
            if lab not in handles:
                handles[lab] = h
                labels.append(lab)
    for kind in sorted({w["kind"] for w in report.get("windows", [])}):
        colour, alpha, label = SHADE.get(kind, ("0.7", 0.2, kind))
        handles[label] = mpatches.Patch(color=colour, alpha=alpha + 0.15)
        labels.append(label)
    top = 1.0 - 0.8 / fig.get_figheight()  # room for the title and two legend rows, in inches
    fig.suptitle(f"{os.path.basename(os.path.abspath(args.run_dir))}: the signals of the error "
                 "decomposition (paper Sec. V-F)", y=0.995, fontsize=11)
    fig.legend([handles[lab] for lab in labels], labels, loc="upper center", ncol=min(len(labels), 5),
               fontsize=9, frameon=False, bbox_to_anchor=(0.5, 1.0 - 0.3 / fig.get_figheight()))
    fig.tight_layout(rect=(0, 0, 1, top))
    save_figure(fig, os.path.join(args.run_dir, "report.png"), "png")
    save_figure(fig, os.path.join(args.run_dir, "report.pdf"), "pdf")
    plt.close(fig)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
