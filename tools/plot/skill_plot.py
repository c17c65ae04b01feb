#!/usr/bin/env python3
"""The figure of `tools/fit_models`: each model's skill on the held-out sessions, against the
no-model baselines, beside what no model could do and the goals.

usage: skill_plot.py OUT_DIR [--ceiling LABEL=FILE ...] [--png FILE]

Reads OUT_DIR/report.csv (tools/fit_models: one row per model and held-out session) and, when
present, OUT_DIR/ceiling_horizon.json and ceiling_open_loop.json (tools/horizon_ceiling's
least-squares map, which fit_models writes); each --ceiling adds another horizon_ceiling result
(e.g. `--kernel`), drawn where its "score" says. Writes OUT_DIR/skill.png (or --png FILE)
atomically. One panel per held-out session and score (at the horizon, open loop): per model a
bar, its skill 1 - RMSE / RMSE_rigid against the rigid baseline, and a dot, its skill against
the rigid baseline turning with the grasp; the baseline's own skill against the rigid one
(dotted), the maps' skills (dashed) and the goal (solid). A model whose replay diverged is
drawn at the axis's left end with "diverged".

Exit status: 0 ok, 2 bad input (one line, nothing written), 3 numpy or matplotlib cannot be
imported.
"""
import argparse
import csv
import json
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from atomic_io import save_atomically  # noqa: E402

EXIT_MISSING_MODULE = 3
# The goals the fits are held to (docs/horizon.md, "The goals, measured").
GOALS = {"horizon": 0.5, "open loop": 0.25}
# Skills below this are drawn at it (a diverged or far-off model would squeeze every other bar).
FLOOR = -1.0
COLUMNS = {"horizon": ("horizon_skill", "horizon_skill_turning", "horizon_turning_m", "horizon_rigid_m"),
           "open loop": ("open_loop_skill", "open_loop_skill_turning", "open_loop_turning_m", "open_loop_rigid_m")}


class BadInput(Exception):
    pass


def read_report(path):
    """[(model, session, {score: (skill, skill_vs_turning, turning_vs_rigid)})] in the file's order."""
    try:
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
    except OSError as e:
        raise BadInput("%s: %s" % (path, e.strerror or e))
    if not rows:
        raise BadInput("%s: no rows" % path)
    out = []
    for line, r in enumerate(rows, start=2):
        try:
            scores = {}
            for score, (skill, vs_turning, turning, rigid) in COLUMNS.items():
                t, g = float(r[turning]), float(r[rigid])
                scores[score] = (float(r[skill]), float(r[vs_turning]), 1 - t / g if g > 0 else float("nan"))
            out.append((r["model"], r["session"], scores))
        except KeyError as e:
            raise BadInput("%s: no column %s (a report.csv of tools/fit_models has it)" % (path, e))
        except (TypeError, ValueError) as e:
            raise BadInput("%s:%d: %s" % (path, line, e))
    return out


def read_ceiling(label, path):
    """(label, score, {session: skill}) of a tools/horizon_ceiling --out file."""
    try:
        with open(path) as f:
            j = json.load(f)
        score = j["score"]
        skills = {name: s["skill"] for name, s in j["held_out"].items()}
    except OSError as e:
        raise BadInput("%s: %s" % (path, e.strerror or e))
    except (ValueError, KeyError, TypeError) as e:
        raise BadInput("%s: not a tools/horizon_ceiling result (%s)" % (path, e))
    if score not in GOALS:
        raise BadInput("%s: score %r; expected horizon or open loop" % (path, score))
    return label, score, skills


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("out_dir")
    ap.add_argument("--ceiling", action="append", default=[], metavar="LABEL=FILE",
                    help="another tools/horizon_ceiling result to draw (repeatable)")
    ap.add_argument("--png", help="write here instead of OUT_DIR/skill.png")
    a = ap.parse_args(argv)
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as e:
        print("skill_plot.py: %s cannot import %s (Debian: apt-get install python3-matplotlib)" % (sys.executable, e.name),
              file=sys.stderr)
        return EXIT_MISSING_MODULE
    try:
        rows = read_report(os.path.join(a.out_dir, "report.csv"))
        ceilings = []
        for score in GOALS:
            path = os.path.join(a.out_dir, "ceiling_%s.json" % score.replace(" ", "_"))
            if os.path.exists(path):
                ceilings.append(read_ceiling("least-squares map", path))
        for spec in a.ceiling:
            label, sep, path = spec.partition("=")
            if not sep or not label or not path:
                raise BadInput("--ceiling %s: expected LABEL=FILE" % spec)
            ceilings.append(read_ceiling(label, path))
    except BadInput as e:
        print("skill_plot.py: %s" % e, file=sys.stderr)
        return 2

    sessions = list(dict.fromkeys(s for _, s, _ in rows))
    fig, axes = plt.subplots(len(sessions), 2, figsize=(13, 1.6 + 0.42 * len(rows)), squeeze=False)
    styles = ["--", "-."]

    def line(ax, x, text, at=1.0, **style):
        """A vertical reference line, its value written beside it, from `at` (axes fraction) down,
        or up from the bottom when `at` is 0 (so that lines close together keep their labels apart)."""
        ax.axvline(x, **style)
        ax.annotate(text, (x, at), xycoords=("data", "axes fraction"), xytext=(2, 2 if at == 0 else -2),
                    textcoords="offset points", rotation=90, va="bottom" if at == 0 else "top", ha="left", fontsize=7,
                    color=style.get("color", "black"))

    for i, session in enumerate(sessions):
        models = [(m, sc) for m, s, sc in rows if s == session]
        for k, score in enumerate(GOALS):
            ax = axes[i][k]
            y = list(range(len(models)))[::-1]
            skills = [sc[score][0] for _, sc in models]
            drawn = [FLOOR if not math.isfinite(v) or v < FLOOR else v for v in skills]
            ax.barh(y, [d - FLOOR for d in drawn], left=FLOOR, height=0.6, color="tab:blue", alpha=0.55)
            turning = [sc[score][1] for _, sc in models]
            ax.plot([max(FLOOR, v) if math.isfinite(v) else FLOOR for v in turning], y, "o", color="tab:red", ms=5)
            for yy, v in zip(y, skills):
                if not math.isfinite(v) or v < FLOOR:
                    ax.text(FLOOR + 0.02, yy, "diverged" if not math.isfinite(v) else "%.2f" % v, va="center", fontsize=8)
            ax.axvline(0, color="black", lw=1)
            line(ax, GOALS[score], "goal %.2f" % GOALS[score], at=0, color="tab:green", lw=2)
            turn = [sc[score][2] for _, sc in models if math.isfinite(sc[score][2])]
            if turn:
                line(ax, turn[0], "turning baseline %+.2f" % turn[0], color="tab:red", ls=":", lw=1.5)
            n = 0
            for label, s, skills_by_session in ceilings:
                if s == score and skills_by_session.get(session) is not None:
                    v = skills_by_session[session]
                    line(ax, v, "%s %+.2f" % (label, v), at=1.0 - 0.4 * (n % 2), color="tab:purple",
                         ls=styles[n % len(styles)], lw=1.5)
                    n += 1
            ax.set_yticks(y)
            ax.set_yticklabels([m for m, _ in models], fontsize=8)
            ax.set_xlim(FLOOR, 1.0)
            ax.set_title("%s: %s" % (session, "at the horizon" if score == "horizon" else "open loop"), fontsize=10)
            ax.set_xlabel("skill = 1 − RMSE / RMSE of the baseline")
            ax.grid(axis="x", alpha=0.3)
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch
    fig.legend(handles=[Patch(color="tab:blue", alpha=0.55, label="a model's skill against the rigid baseline"),
                        Line2D([], [], marker="o", color="tab:red", ls="", label="its skill against the rigid baseline turning with the grasp"),
                        Line2D([], [], color="tab:red", ls=":", label="the turning baseline's own skill against the rigid one"),
                        Line2D([], [], color="tab:purple", ls="--", label="no model: a map of the same inputs (tools/horizon_ceiling)"),
                        Line2D([], [], color="tab:green", lw=2, label="the goal")],
               loc="lower center", ncol=3, fontsize=8, frameon=False)
    fig.tight_layout(rect=(0, 0.06, 1, 1))
    png = a.png or os.path.join(a.out_dir, "skill.png")
    save_atomically(lambda f: fig.savefig(f, format="png", dpi=110), png)
    print("wrote %s" % png)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
