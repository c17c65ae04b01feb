#!/usr/bin/env python3
"""The ablation figures of `clothmpc plot` (the paper's Sec. IV-B and V) from a sweep folder.

usage: sweep_plot.py SWEEP_DIR [--figure NAME] [--out DIR]
       sweep_plot.py --list

Reads SWEEP_DIR/matrix.resolved.json (written by `clothmpc sweep`; its "matrix" member is the
matrix file as written, whose optional "plot" object names the figure and its options) and
SWEEP_DIR/results.csv (one row per run: hash, each axis, seed, status, every scalar KPI), and
for some figures the run folders SWEEP_DIR/runs/<hash> (run.config.json, log.csv,
report.json). The figure is /plot/figure of the matrix, or --figure. Writes <figure>.png,
<figure>.pdf and <figure>.json (the numbers the figure shows) into SWEEP_DIR or --out, each
atomically (a temporary file in the folder, then rename). Runs that did not finish (failed or
pending) are drawn as gaps and counted in the title; they are never dropped silently.

Every option of a figure has a default (see FIGURES below, or the figure's docstring); an
unknown option in /plot is an error, as unknown config keys are everywhere in clothmpc.

Exit status: 0 ok, 2 bad input (one line on stderr, nothing written), 3 numpy or matplotlib
cannot be imported.
"""
import argparse
import csv
import json
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from atomic_io import save_atomically  # noqa: E402

EXIT_BAD_INPUT = 2
EXIT_MISSING_MODULE = 3
RESOLVED_FORMAT = "clothmpc-sweep-resolved/1"
PLOT_FORMAT = "clothmpc-plot/1"
# Small PNGs (docs/ablations/ keeps them under 200 kB); the PDF is the vector version.
PNG_DPI = 110


class Fail(Exception):
    """A bad input: one line on stderr, exit 2, nothing written."""


# ---------------------------------------------------------------------------------------
# The sweep folder.

class Run:
    """One planned run: its point, status and KPIs (None where results.csv has no value)."""

    def __init__(self, sweep, index, hash_, point, seed):
        self.sweep = sweep
        self.index = index
        self.hash = hash_
        self.point = point
        self.seed = seed
        self.status = "pending"
        self.kpis = {}
        self.dir = os.path.join(sweep.dir, "runs", hash_)
        self._config = None

    @property
    def ok(self):
        return self.status == "ok"

    def kpi(self, name):
        return self.kpis.get(name) if self.ok else None

    def config(self):
        """The run's resolved config (config.resolved.json, else run.config.json), or {}."""
        if self._config is None:
            self._config = {}
            for name in ("config.resolved.json", "run.config.json"):
                path = os.path.join(self.dir, name)
                if os.path.isfile(path):
                    try:
                        with open(path) as f:
                            self._config = json.load(f)
                    except (OSError, ValueError) as e:
                        raise Fail(f"{path}: cannot read ({e})")
                    break
        return self._config

    def value(self, pointer):
        """The value at `pointer`: the run's axis value, else its config's (a run that has not
        started has none), else the matrix's /set, else None."""
        if pointer in self.point:
            return self.point[pointer]
        v = lookup(self.config(), pointer)
        if v is not None:
            return v
        for p, x in self.sweep.matrix.get("set", {}).items():
            if pointer == p:
                return x
            if pointer.startswith(p + "/"):
                return lookup(x, pointer[len(p):])
        return None


def lookup(v, pointer):
    """The value at a JSON pointer inside v, or None."""
    for token in pointer.split("/")[1:]:
        token = token.replace("~1", "/").replace("~0", "~")
        if isinstance(v, dict) and token in v:
            v = v[token]
        elif isinstance(v, list) and token.isdigit() and int(token) < len(v):
            v = v[int(token)]
        else:
            return None
    return v


class Sweep:
    def __init__(self, sweep_dir):
        self.dir = sweep_dir
        if not os.path.isdir(sweep_dir):
            raise Fail(f"{sweep_dir}: not a sweep folder (no such directory)")
        self.resolved_path = os.path.join(sweep_dir, "matrix.resolved.json")
        self.results_path = os.path.join(sweep_dir, "results.csv")
        if not os.path.isfile(self.resolved_path):
            raise Fail(f"{sweep_dir}: not a sweep folder (no matrix.resolved.json; clothmpc sweep writes it)")
        try:
            with open(self.resolved_path) as f:
                resolved = json.load(f)
        except ValueError as e:
            raise Fail(f"{self.resolved_path}: not valid JSON ({e})")
        except OSError as e:
            raise Fail(f"{self.resolved_path}: cannot read ({e.strerror})")
        if not isinstance(resolved, dict) or resolved.get("format") != RESOLVED_FORMAT:
            got = resolved.get("format") if isinstance(resolved, dict) else type(resolved).__name__
            raise Fail(f"{self.resolved_path}: /format = {json.dumps(got)}; expected \"{RESOLVED_FORMAT}\"")
        self.matrix = resolved.get("matrix", {})
        if not isinstance(self.matrix, dict) or not isinstance(resolved.get("runs"), list):
            raise Fail(f"{self.resolved_path}: expected /matrix (an object) and /runs (a list)")
        self.matrix_file = resolved.get("matrix_file", "")
        self.name = self.matrix.get("name") or os.path.splitext(os.path.basename(self.matrix_file))[0]
        self.plot = self.matrix.get("plot", {})
        if not isinstance(self.plot, dict):
            raise Fail(f"{self.resolved_path}: /matrix/plot = {json.dumps(self.plot)}; expected an object")
        self.axes = [a.get("pointer") for a in self.matrix.get("axes", []) if isinstance(a, dict)]
        if not os.path.isfile(self.results_path):
            raise Fail(f"{sweep_dir}: no results.csv (clothmpc sweep writes it next to matrix.resolved.json)")
        try:
            with open(self.results_path, newline="") as f:
                rows = list(csv.reader(f))
        except (OSError, csv.Error) as e:
            raise Fail(f"{self.results_path}: cannot read ({e})")
        if not rows or "hash" not in rows[0] or "status" not in rows[0]:
            raise Fail(f"{self.results_path}:1: expected a header with hash, the axes, seed, status and the KPIs")
        self.header = rows[0]
        status_col = self.header.index("status")
        self.kpi_columns = self.header[status_col + 1:]
        by_hash = {}
        for line, row in enumerate(rows[1:], start=2):
            if len(row) != len(self.header):
                raise Fail(f"{self.results_path}:{line}: {len(row)} fields, expected {len(self.header)}")
            by_hash[row[0]] = row
        self.runs = []
        for r in resolved["runs"]:
            run = Run(self, r.get("index", len(self.runs)), r.get("hash", ""), r.get("point", {}), r.get("seed"))
            row = by_hash.get(run.hash)
            if row is not None:
                run.status = row[status_col] or "pending"
                for name, cell in zip(self.kpi_columns, row[status_col + 1:]):
                    if cell != "":
                        try:
                            run.kpis[name] = float(cell)
                        except ValueError:
                            pass  # a non-numeric KPI (none today) is not plotted
            self.runs.append(run)

    # -- checks the figures use
    def finished(self):
        return [r for r in self.runs if r.ok]

    def counts(self):
        c = {"total": len(self.runs), "finished": 0, "failed": 0, "pending": 0}
        for r in self.runs:
            c["finished" if r.ok else "failed" if r.status == "failed" else "pending"] += 1
        return c

    def count_text(self):
        c = self.counts()
        s = f"{c['finished']} of {c['total']} runs finished"
        rest = [f"{c[k]} {k}" for k in ("failed", "pending") if c[k]]
        return s + (f" ({', '.join(rest)}: drawn as gaps)" if rest else "")

    def need_axis(self, figure, option, pointer):
        if pointer not in self.header:
            axes = ", ".join(self.axes) or "(none)"
            raise Fail(f"{self.results_path}:1: no column \"{pointer}\" (figure {figure} takes it from /plot/{option}); "
                       f"the axes are: {axes}")

    def need_kpi(self, figure, option, name):
        if name not in self.kpi_columns:
            raise Fail(f"{self.results_path}:1: no column \"{name}\" (figure {figure}, /plot/{option}); "
                       f"KPI columns: {', '.join(self.kpi_columns) or '(none)'}")


def key_of(run, pointers):
    return tuple(json.dumps(run.point.get(p), sort_keys=True) for p in pointers)


def distinct(runs, pointers):
    """The distinct keys of `pointers` over `runs`, in plan order."""
    seen = []
    for r in runs:
        k = key_of(r, pointers)
        if k not in seen:
            seen.append(k)
    return seen


def mean_or_none(values):
    v = [x for x in values if x is not None and math.isfinite(x)]
    return sum(v) / len(v) if v else None


# ---------------------------------------------------------------------------------------
# Labels.

SHORT = {
    "/controller/horizon_steps": "H_p", "/controller/ts_s": "T_s", "/controller/q": "q", "/controller/r": "r",
    "/controller/parametrisation": "", "/observer/vision_weight": "W_V", "/observer/filter/alpha": "α",
    "/observer/filter": "", "/com": "COM", "/bsom": "B-SOM", "/som": "SOM", "/com/n_rows": "COM n",
    "/bsom/n_rows": "B-SOM n", "/som/n_rows": "SOM n", "/solver": "", "/robot": "", "/reference/trajectory": "traj",
    "/disturbances/camera_block": "camera block", "/disturbances/push": "push", "/seed": "seed",
}


def plugin_label(v):
    name = v.get("plugin", "?")
    short = name.split("/")[-1]
    if short == "ema":
        a = v.get("alpha", 0.66)
        return "none (EMA α 1)" if a == 1 else f"EMA α {a:g}"
    if short == "sma":
        return f"SMA w {v.get('window_samples', 3):g}"
    if short == "wma":
        return "WMA [" + ",".join(f"{w:g}" for w in v.get("weights", [3, 2, 1])) + "]"
    if short == "nlopt":
        alg = v.get("algorithm", "slsqp")
        local = "/" + v.get("local_algorithm", "slsqp").upper() if alg.startswith("auglag") else ""
        return f"NLopt {alg.upper()}{local}"
    if short == "ipopt":
        return "Ipopt"
    if short == "sqp":
        return "SQP"
    if short == "linear_com":
        return f"n {v.get('n_rows', 4)}"
    if short in ("fem_som", "bullet_som"):
        return f"{short.split('_')[0].upper() if short == 'fem_som' else 'Bullet'} n {v.get('n_rows', 4)}"
    if short == "wam_sim":
        return "WAM sim"
    if short == "ideal" and name.startswith("robot/"):
        return "ideal robot"
    params = " ".join(f"{k} {json.dumps(x)}" for k, x in v.items() if k != "plugin")
    return (short + " " + params).strip()


def value_text(pointer, v):
    if isinstance(v, dict) and "plugin" in v:
        return plugin_label(v)
    if isinstance(v, bool):
        return "on" if v else "off"
    if isinstance(v, (int, float)):
        if pointer.endswith("_s"):
            return f"{v * 1e3:g} ms"
        return f"{v:g}"
    if isinstance(v, list):
        if not v:
            return "none"
        if all(isinstance(x, (int, float)) for x in v):
            return "[" + ",".join(f"{x:g}" for x in v) + "]"
        return f"{len(v)}"
    if isinstance(v, str):
        base = os.path.basename(v)
        return base[:-5] if base.endswith(".json") else base
    return json.dumps(v)


def label(pointers, key, explicit=None, index=None):
    if explicit is not None and index is not None:
        return explicit[index]
    parts = []
    for p, k in zip(pointers, key):
        v = json.loads(k)
        short = SHORT.get(p, p.rsplit("/", 1)[-1])
        text = value_text(p, v)
        parts.append(f"{short} {text}".strip() if short else text)
    return ", ".join(parts) if parts else "all"


def check_labels(sweep, figure, option, labels, n):
    if labels is None:
        return
    if not isinstance(labels, list) or len(labels) != n or not all(isinstance(s, str) for s in labels):
        raise Fail(f"{sweep.resolved_path}: /matrix/plot/{option} = {json.dumps(labels)}; expected a list of {n} "
                   f"strings (figure {figure} has {n} distinct values there, in plan order)")


# ---------------------------------------------------------------------------------------
# Figure helpers.

def title(fig, sweep, text):
    fig.suptitle(f"{text}\n{sweep.name}: {sweep.count_text()}", fontsize=10)


def finish(fig):
    """Lays the panels out below the two-line title (tight_layout makes room for suptitle)."""
    fig.tight_layout()


def log_axis(ax, axis="y"):
    """A log axis with plain numbers (1, 2, 5, 0.3) instead of 10^x for short spans, where
    matplotlib's default labels of the minor ticks read 4 × 10^0."""
    from matplotlib.ticker import FuncFormatter, NullFormatter
    (ax.set_yscale if axis == "y" else ax.set_xscale)("log")
    a = ax.yaxis if axis == "y" else ax.xaxis
    lo, hi = ax.get_ylim() if axis == "y" else ax.get_xlim()
    plain = FuncFormatter(lambda v, _: f"{v:g}")

    def one_two_five(v, _):
        m = v / 10 ** math.floor(math.log10(v) + 1e-9) if v > 0 else 0
        return f"{v:g}" if min(abs(m - 2), abs(m - 5)) < 1e-6 else ""
    a.set_major_formatter(plain)
    a.set_minor_formatter(FuncFormatter(one_two_five) if lo > 0 and hi / lo < 1000 else NullFormatter())


def gap_marks(ax, xs, plt):
    """Marks x positions of runs without a value at the bottom of the axes ('x', grey)."""
    if not xs:
        return
    from matplotlib.transforms import blended_transform_factory
    tr = blended_transform_factory(ax.transData, ax.transAxes)
    ax.plot(xs, [0.02] * len(xs), linestyle="none", marker="x", color="0.35", ms=6, transform=tr, clip_on=False,
            label=f"not finished ({len(xs)})")


# ---------------------------------------------------------------------------------------
# hp_analysis: Fig. hpanalysis_Du_020 (Sec. IV-B).

def fig_hp_analysis(sweep, o, plt, np):
    """KPI1 and KPI2 against H_p (Ts 10 ms, n 4 in the paper), with the paper's two lines: the
    error line at the smallest H_p from which every longer horizon stays within error_margin
    (10 %) of the minimum error, and the time line at the first H_p at or after it whose mean
    solve time exceeds Ts; the window between them is the paper's range of good horizons
    ([11, 16] there)."""
    fname = "hp_analysis"
    sweep.need_axis(fname, "x", o["x"])
    sweep.need_kpi(fname, "kpi_error", o["kpi_error"])
    sweep.need_kpi(fname, "kpi_time", o["kpi_time"])
    ts = o["ts_s"]
    if ts is None:
        for r in sweep.runs:
            ts = r.value("/controller/ts_s")
            if ts is not None:
                break
    if not isinstance(ts, (int, float)):
        raise Fail(f"{sweep.resolved_path}: /matrix/plot/ts_s is missing and no run folder gives /controller/ts_s; "
                   "give the sampling time in s")
    hps = sorted({json.loads(k[0]) for k in distinct(sweep.runs, [o["x"]])})
    points = []
    for hp in hps:
        rs = [r for r in sweep.runs if r.point.get(o["x"]) == hp]
        e = mean_or_none([r.kpi(o["kpi_error"]) for r in rs])
        t = mean_or_none([r.kpi(o["kpi_time"]) for r in rs])
        points.append({"hp": hp, "runs": len(rs), "finished": sum(r.ok for r in rs),
                       o["kpi_error"]: e, o["kpi_time"]: t})
    done = [p for p in points if p[o["kpi_error"]] is not None]
    best = min(done, key=lambda p: p[o["kpi_error"]])
    threshold = (1 + o["error_margin"]) * best[o["kpi_error"]]
    hp_error = None
    for p in reversed(done):  # from the longest horizon down, while within the margin
        if p[o["kpi_error"]] > threshold:
            break
        hp_error = p["hp"]
    hp_time = None
    for p in points:
        t = p[o["kpi_time"]]
        if hp_error is not None and p["hp"] >= hp_error and t is not None and t > ts:
            hp_time = p["hp"]
            break
    window = None
    if hp_error is not None:
        inside = [p["hp"] for p in done if p["hp"] >= hp_error and (hp_time is None or p["hp"] < hp_time)]
        window = [hp_error, max(inside)] if inside else None

    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(7.5, 6.2), sharex=True)
    x = np.array([p["hp"] for p in points], dtype=float)
    e = np.array([np.nan if p[o["kpi_error"]] is None else p[o["kpi_error"]] * 1e3 for p in points])
    t = np.array([np.nan if p[o["kpi_time"]] is None else p[o["kpi_time"]] * 1e3 for p in points])
    ax1.plot(x, e, "o-", ms=3, color="k", lw=1.2, label="KPI$_1$")
    ax1.axhline(threshold * 1e3, color="tab:blue", ls=":", lw=1,
                label=f"{1 + o['error_margin']:.2g} × minimum ({threshold * 1e3:.4g} mm)")
    ax2.plot(x, t, "o-", ms=3, color="k", lw=1.2, label="KPI$_2$ (mean solve time)")
    ax2.axhline(ts * 1e3, color="tab:red", ls=":", lw=1, label=f"$T_s$ = {ts * 1e3:g} ms")
    for ax in (ax1, ax2):
        if hp_error is not None:
            ax.axvline(hp_error, color="tab:blue", lw=1.5, label=f"error line: $H_p$ = {hp_error}")
        if hp_time is not None:
            ax.axvline(hp_time, color="tab:red", lw=1.5, label=f"time line: $H_p$ = {hp_time}")
        if window is not None:
            ax.axvspan(window[0], window[1], color="tab:green", alpha=0.12, lw=0,
                       label=f"window [{window[0]}, {window[1]}]")
        gap_marks(ax, [p["hp"] for p in points if p[o["kpi_error"]] is None], plt)
        ax.grid(True, lw=0.3)
    if o["log_error"]:
        log_axis(ax1)
    if o["log_time"]:
        log_axis(ax2)
    ax1.set_ylabel("KPI$_1$ [mm]")
    ax2.set_ylabel("KPI$_2$ [ms]")
    ax2.set_xlabel("$H_p$ [steps]")
    paper = o["paper_window_hp"]
    if paper:
        from matplotlib.transforms import blended_transform_factory
        ax1.plot(paper, [0.97, 0.97], transform=blended_transform_factory(ax1.transData, ax1.transAxes), lw=5,
                 color="tab:orange", solid_capstyle="butt", label=f"the paper's window [{paper[0]}, {paper[1]}]")
    ax1.legend(fontsize=7, loc="upper right")
    ax2.legend(fontsize=7, loc="upper center")
    title(fig, sweep, f"KPIs depending on $H_p$, $T_s$ = {ts * 1e3:g} ms (paper Fig. hpanalysis"
          + (f"; its window [{paper[0]}, {paper[1]}])" if paper else ")"))
    finish(fig)
    numbers = {"ts_s": ts, "error_margin": o["error_margin"], "kpi_error": o["kpi_error"], "kpi_time": o["kpi_time"],
               "kpi1_min_m": best[o["kpi_error"]], "hp_at_min": best["hp"], "error_threshold_m": threshold,
               "hp_error_line": hp_error, "hp_time_line": hp_time, "window_hp": window,
               "paper_window_hp": paper, "points": points}
    return fig, numbers


# ---------------------------------------------------------------------------------------
# Grouped bars: model_sizes, som_sizes, filters, solvers, disturbances.

def bars(sweep, fname, o, plt, np, heading, colour_of=None):
    """Grouped bars: one group per distinct value of o["groups"], one bar per value of
    o["series"], one panel per entry of o["panels"] ({"kpi", "scale", "unit", "label", "log",
    "ts_line", "hline_m", "stack"}). Repetitions are averaged (min..max as error bars); a cell
    without a finished run is an empty hatched slot marked n/a."""
    groups_p, series_p = o["groups"], o["series"]
    if not isinstance(groups_p, list) or not isinstance(series_p, list):
        raise Fail(f"{sweep.resolved_path}: /matrix/plot: figure {fname} needs groups and series (lists of axis pointers)")
    for p in groups_p:
        sweep.need_axis(fname, "groups", p)
    for p in series_p:
        sweep.need_axis(fname, "series", p)
    panels = o["panels"]
    for i, pan in enumerate(panels):
        for k in (pan["stack"] if "stack" in pan else [pan["kpi"]]):
            sweep.need_kpi(fname, f"panels/{i}", k)
    gkeys, skeys = distinct(sweep.runs, groups_p), distinct(sweep.runs, series_p)
    check_labels(sweep, fname, "group_labels", o["group_labels"], len(gkeys))
    check_labels(sweep, fname, "series_labels", o["series_labels"], len(skeys))
    glabels = [label(groups_p, k, o["group_labels"], i) for i, k in enumerate(gkeys)]
    slabels = [label(series_p, k, o["series_labels"], i) for i, k in enumerate(skeys)]
    cells = []
    for gi, g in enumerate(gkeys):
        for si, s in enumerate(skeys):
            rs = [r for r in sweep.runs if key_of(r, groups_p) == g and key_of(r, series_p) == s]
            cell = {"group": glabels[gi], "series": slabels[si], "runs": len(rs), "finished": sum(r.ok for r in rs),
                    "failed": sum(r.status == "failed" for r in rs), "hashes": [r.hash for r in rs]}
            shown = [k for pan in panels for k in (pan["stack"] if "stack" in pan else [pan["kpi"]])]
            for k in shown + [k for k in RECORDED if k not in shown and k in sweep.kpi_columns]:
                vals = [r.kpi(k) for r in rs if r.kpi(k) is not None]
                cell[k] = mean_or_none(vals)
                if len(vals) > 1:
                    cell[k + "_min"], cell[k + "_max"] = min(vals), max(vals)
            ts = [r.value("/controller/ts_s") for r in rs]
            cell["ts_s"] = next((t for t in ts if isinstance(t, (int, float))), None)
            cells.append(cell)
    cell_at = {(c["group"], c["series"]): c for c in cells}
    n_g, n_s = len(gkeys), len(skeys)
    width = 0.8 / n_s
    fig_w = max(6.5, min(16, 1.0 + n_g * (0.5 + 0.32 * n_s)))
    fig, axes = plt.subplots(len(panels), 1, figsize=(fig_w, 2.6 * len(panels) + 1.2), sharex=True, squeeze=False)
    cmap = plt.get_cmap("tab10")
    xs = np.arange(n_g)
    for ax, pan in zip(axes[:, 0], panels):
        scale = pan.get("scale", 1.0)
        if "stack" in pan:
            for si in range(n_s):
                bottom = np.zeros(n_g)
                for ki, k in enumerate(pan["stack"]):
                    h = np.array([np.nan if cell_at[(gl, slabels[si])][k] is None else cell_at[(gl, slabels[si])][k] * scale
                                  for gl in glabels])
                    ax.bar(xs - 0.4 + width * (si + 0.5), np.nan_to_num(h), width * 0.9, bottom=bottom,
                           color=cmap(ki), label=pan.get("labels", pan["stack"])[ki] if si == 0 else None)
                    bottom += np.nan_to_num(h)
        else:
            k = pan["kpi"]
            for si in range(n_s):
                pos = xs - 0.4 + width * (si + 0.5)
                for gi, gl in enumerate(glabels):
                    c = cell_at[(gl, slabels[si])]
                    colour = colour_of(gkeys[gi]) if colour_of and n_s == 1 else cmap(si)
                    v = c[k]
                    if v is None:
                        ax.bar(pos[gi], 0, width * 0.9, color="none")
                        ax.text(pos[gi], 0.02, "n/a" + (f"\n{c['failed']} failed" if c["failed"] else ""),
                                transform=ax.get_xaxis_transform(), ha="center", va="bottom", fontsize=6, color="0.3")
                        continue
                    yerr = None
                    if k + "_min" in c:
                        yerr = [[(v - c[k + "_min"]) * scale], [(c[k + "_max"] - v) * scale]]
                    ax.bar(pos[gi], v * scale, width * 0.9, color=colour, yerr=yerr, capsize=2,
                           label=slabels[si] if gi == 0 and n_s > 1 else None)
                    if pan.get("values", True):
                        ax.text(pos[gi], v * scale, pan.get("fmt", "{:.3g}").format(v * scale), ha="center",
                                va="bottom", fontsize=6, rotation=90 if n_s > 3 else 0)
                    if c["finished"] < c["runs"]:
                        ax.text(pos[gi], 0.02, f"{c['finished']}/{c['runs']}", transform=ax.get_xaxis_transform(),
                                ha="center", va="bottom", fontsize=6, color="w")
            if pan.get("ts_line"):
                for gi, gl in enumerate(glabels):
                    ts = next((cell_at[(gl, s)]["ts_s"] for s in slabels if cell_at[(gl, s)]["ts_s"] is not None), None)
                    if ts is not None:
                        ax.hlines(ts * scale, gi - 0.45, gi + 0.45, color="tab:red", lw=1.2,
                                  label="$T_s$" if gi == 0 else None)
            if pan.get("hline_m") is not None:
                ax.axhline(pan["hline_m"] * scale, color="tab:red", ls="--", lw=1, label=pan.get("hline_label"))
        if pan.get("log"):
            log_axis(ax)
            lo, hi = ax.get_ylim()
            ax.set_ylim(lo, hi * 4)  # room for the value labels and the legend above the bars
        elif pan.get("zero", True):
            lo, hi = ax.get_ylim()
            ax.set_ylim(lo, hi * 1.3)
        else:
            # Differences of a few % between the bars: zoom onto them (the values are printed).
            vals = [c[pan["kpi"]] * scale for c in cells if c.get(pan["kpi"]) is not None]
            span = max(vals) - min(vals) or abs(max(vals)) * 0.01 or 1.0
            ax.set_ylim(min(vals) - 1.5 * span, max(vals) + 1.5 * span)
        ax.set_ylabel(pan.get("label", pan.get("kpi", "")) + (f" [{pan['unit']}]" if pan.get("unit") else ""))
        ax.grid(True, axis="y", lw=0.3)
        handles, labs = ax.get_legend_handles_labels()
        if handles:
            ax.legend(fontsize=7, loc="upper left", ncol=min(4, len(handles)), framealpha=0.8)
    axes[-1, 0].set_xticks(xs)
    axes[-1, 0].set_xticklabels(glabels, fontsize=7, rotation=o.get("rotate_labels", 0),
                                ha="right" if o.get("rotate_labels", 0) else "center")
    title(fig, sweep, heading)
    finish(fig)
    numbers = {"groups": glabels, "series": slabels, "group_by": groups_p, "series_by": series_p, "cells": cells}
    return fig, numbers


def best_series(numbers, kpi):
    """Per group, the series with the lowest mean `kpi`."""
    out = {}
    for g in numbers["groups"]:
        cs = [c for c in numbers["cells"] if c["group"] == g and c.get(kpi) is not None]
        out[g] = min(cs, key=lambda c: c[kpi])["series"] if cs else None
    return out


# KPIs every bar cell records in the JSON besides those drawn: what went wrong in a run.
RECORDED = ("kpi1_m", "kpi2_s", "kpi2_max_s", "timeouts", "fallback_steps", "solver_failures", "feedback_accepted",
            "feedback_far", "feedback_late", "vision_unusable", "max_link_error_m")

KPI1_MM = {"kpi": "kpi1_m", "scale": 1e3, "unit": "mm", "label": "KPI$_1$"}
KPI1_CM = {"kpi": "kpi1_m", "scale": 1e2, "unit": "cm", "label": "KPI$_1$"}
KPI2_MS = {"kpi": "kpi2_s", "scale": 1e3, "unit": "ms", "label": "KPI$_2$", "ts_line": True}


def fig_model_sizes(sweep, o, plt, np):
    """Fig. 5_3_mdlszs (Sec. V-C): KPI1 for COM/B-SOM sizes {4/4, 4/7, 7/7} in five situations;
    the paper's claim is that n 4 for both is best (larger meshes cost more time than they
    gain in accuracy)."""
    fig, n = bars(sweep, "model_sizes", o, plt, np, "RMSE with different linear model sizes COM/B-SOM "
                  "(paper Fig. mdlszs: 4/4 best)")
    n["best_series_per_group"] = best_series(n, "kpi1_m")
    first = n["series"][0] if n["series"] else None
    n["groups_where_first_series_is_best"] = sum(v == first for v in n["best_series_per_group"].values())
    return fig, n


def fig_som_sizes(sweep, o, plt, np):
    """Sec. IV-B: the nonlinear SOM at n 10 and 13 with COM/B-SOM sizes 4 and 7; which size
    pairs are nested sub-meshes ((n_L - 1) = p (n_S - 1)) and which are resampled."""
    fig, n = bars(sweep, "som_sizes", o, plt, np, "SOM sizes and COM/B-SOM sizes (paper Sec. IV-B; "
                  "nested: (n_L-1) = p (n_S-1))")
    pairs = []
    for r in sweep.runs:
        sizes = {}
        for name, ptr in (("som", "/som/n_rows"), ("bsom", "/bsom/n_rows"), ("com", "/com/n_rows")):
            v = r.value(ptr)
            if isinstance(v, int):
                sizes[name] = v
        if len(sizes) == 3:
            def rel(a, b):
                return "same" if a == b else "nested" if (a - 1) % (b - 1) == 0 else "resampled"
            pairs.append({"hash": r.hash, **sizes, "som_to_bsom": rel(sizes["som"], sizes["bsom"]),
                          "bsom_to_com": rel(sizes["bsom"], sizes["com"]), "som_to_com": rel(sizes["som"], sizes["com"])})
    n["mesh_pairs"] = pairs
    n["best_series_per_group"] = best_series(n, "kpi1_m")
    return fig, n


def filter_colour(key):
    v = json.loads(key[0]) if key else None
    kind = v.get("plugin", "") if isinstance(v, dict) else ""
    if kind == "observer/ema" and v.get("alpha", 0.66) == 1:
        return "0.55"
    return {"observer/ema": "tab:blue", "observer/sma": "tab:orange", "observer/wma": "tab:green"}.get(kind, "tab:gray")


def fig_filters(sweep, o, plt, np):
    """Sec. IV-C (eq. 4_filtereq): the feedback filter in front of the B-SOM, none / SMA / WMA /
    EMA with their weights; the paper's claim: EMA α 0.66 gave the best results (KPI1 < 6 cm,
    KPI2 < Ts)."""
    fig, n = bars(sweep, "filters", o, plt, np, "Feedback filters (paper Sec. IV-C: EMA α 0.66 best, "
                  "KPI$_1$ < 6 cm, KPI$_2$ < $T_s$)", colour_of=filter_colour)
    cs = [c for c in n["cells"] if c.get("kpi1_m") is not None]
    n["best"] = min(cs, key=lambda c: c["kpi1_m"])["group"] if cs else None
    limit = o["kpi1_limit_m"]
    for c in n["cells"]:
        c["meets_paper_criteria"] = (c.get("kpi1_m") is not None and c["kpi1_m"] < limit and c.get("kpi2_s") is not None
                                     and c["ts_s"] is not None and c["kpi2_s"] < c["ts_s"])
    n["kpi1_limit_m"] = limit
    return fig, n


def fig_solvers(sweep, o, plt, np):
    """Sec. III-B: the paper's problem on Ipopt against NLopt's algorithms and clothmpc's SQP,
    with the rigid link as an equality (the paper) or the TCP-pose variables; KPI1, KPI2 and
    how often a solve failed or the loop fell back on the previous sequence."""
    fig, n = bars(sweep, "solvers", o, plt, np, "Solvers and parametrisations (the paper: Ipopt, rigid-link "
                  "equality; KPI$_1$ 1.1856 mm)")
    ref = o["kpi1_reference_m"]
    for c in n["cells"]:
        if c.get("kpi1_m") is not None and ref:
            c["kpi1_vs_reference"] = c["kpi1_m"] / ref - 1
    n["kpi1_reference_m"] = ref
    return fig, n


def fig_disturbances(sweep, o, plt, np):
    """Sec. V-E, Figs. 5_4_3_dist1/dist2: the scheme without disturbance, with the camera
    blocked, and with the camera blocked plus the human push; KPI1 and what the observer did
    with the vision samples (accepted, discarded as far or late, unusable NaN meshes)."""
    fig, n = bars(sweep, "disturbances", o, plt, np, "Disturbances (paper Sec. V-E: the loop holds; "
                  "5.5 / 5.6 cm on the real robot)")
    base = n["cells"][0] if n["cells"] else None
    for c in n["cells"]:
        if base and base.get("kpi1_m") and c.get("kpi1_m") is not None:
            c["kpi1_vs_first"] = c["kpi1_m"] / base["kpi1_m"] - 1
    return fig, n


# ---------------------------------------------------------------------------------------
# control_analysis: Fig. 5_3_ctrl_analysis (Sec. V-C).

def fig_control_analysis(sweep, o, plt, np):
    """Heat maps of KPI1 over Ts (rows) x H_p (columns), one per W_V (and the filter α that goes
    with it), on one colour scale, with the best best_fraction (10 %) of all runs circled in
    magenta as the paper's Fig. ctrl_analysis; unfinished cells are hatched."""
    fname = "control_analysis"
    for opt in ("rows", "cols"):
        sweep.need_axis(fname, opt, o[opt])
    for p in o["panels"]:
        sweep.need_axis(fname, "panels", p)
    sweep.need_kpi(fname, "kpi", o["kpi"])
    rows = sorted({json.loads(k[0]) for k in distinct(sweep.runs, [o["rows"]])})
    cols = sorted({json.loads(k[0]) for k in distinct(sweep.runs, [o["cols"]])})
    pkeys = distinct(sweep.runs, o["panels"])
    check_labels(sweep, fname, "panel_labels", o["panel_labels"], len(pkeys))
    first = [json.loads(k) for k in pkeys[0]] if pkeys else []
    plabels = []
    for i, k in enumerate(pkeys):
        if o["panel_labels"]:
            plabels.append(o["panel_labels"][i])
            continue
        vals = [json.loads(x) for x in k]
        main = label(o["panels"][:1], k[:1])
        extra = [label([p], (x,)) for p, x, v, f in zip(o["panels"][1:], k[1:], vals[1:], first[1:]) if v != f]
        plabels.append(main + (f" ({', '.join(extra)})" if extra else ""))
    grid = {}
    cells = []
    for pi, pk in enumerate(pkeys):
        m = np.full((len(rows), len(cols)), np.nan)
        for ri, rv in enumerate(rows):
            for ci, cv in enumerate(cols):
                rs = [r for r in sweep.runs if key_of(r, o["panels"]) == pk and r.point.get(o["rows"]) == rv
                      and r.point.get(o["cols"]) == cv]
                if not rs:
                    continue
                v = mean_or_none([r.kpi(o["kpi"]) for r in rs])
                m[ri, ci] = np.nan if v is None else v
                cells.append({"panel": plabels[pi], "panel_values": {p: json.loads(x) for p, x in zip(o["panels"], pk)},
                              o["rows"]: rv, o["cols"]: cv, "runs": len(rs), "finished": sum(r.ok for r in rs),
                              o["kpi"]: v, "timeouts": mean_or_none([r.kpi("timeouts") for r in rs]),
                              "fallback_steps": mean_or_none([r.kpi("fallback_steps") for r in rs])})
        grid[pi] = m
    done = sorted((c for c in cells if c[o["kpi"]] is not None), key=lambda c: c[o["kpi"]])
    n_best = max(1, int(math.ceil(o["best_fraction"] * len(done) - 1e-9)))
    threshold = done[n_best - 1][o["kpi"]]
    for c in cells:
        c["best"] = c[o["kpi"]] is not None and c[o["kpi"]] <= threshold
    scale = o["scale"]
    vmin, vmax = done[0][o["kpi"]] * scale, done[-1][o["kpi"]] * scale
    import matplotlib.colors as mcolors
    norm = mcolors.LogNorm(vmin, vmax) if o["log_colour"] and vmin > 0 else mcolors.Normalize(vmin, vmax)
    ncol = min(4, len(pkeys))
    nrow = int(math.ceil(len(pkeys) / ncol))
    fig, axes = plt.subplots(nrow, ncol, figsize=(3.1 * ncol + 1.0, 2.5 * nrow + 1.0), squeeze=False)
    cmap = plt.get_cmap(o["colormap"]).copy()
    cmap.set_bad("0.85")
    im = None
    for pi in range(nrow * ncol):
        ax = axes[pi // ncol][pi % ncol]
        if pi >= len(pkeys):
            ax.axis("off")
            continue
        m = grid[pi] * scale
        im = ax.imshow(np.ma.masked_invalid(m), cmap=cmap, norm=norm, origin="lower", aspect="auto")
        for ri in range(len(rows)):
            for ci in range(len(cols)):
                v = m[ri, ci]
                if np.isnan(v):
                    ax.add_patch(plt.Rectangle((ci - 0.5, ri - 0.5), 1, 1, fill=False, hatch="///", color="0.5", lw=0))
                    ax.text(ci, ri, "–", ha="center", va="center", fontsize=7, color="0.3")
                    continue
                ax.text(ci, ri, f"{v:.1f}", ha="center", va="center", fontsize=6,
                        color="w" if norm(v) < 0.55 else "k")  # viridis is dark at the low end
                if v <= threshold * scale * (1 + 1e-12):
                    ax.scatter([ci], [ri], s=260, facecolors="none", edgecolors="m", linewidths=1.6)
        ax.set_xticks(range(len(cols)))
        ax.set_xticklabels([value_text(o["cols"], c) for c in cols], fontsize=7)
        ax.set_yticks(range(len(rows)))
        ax.set_yticklabels([value_text(o["rows"], r) for r in rows], fontsize=7)
        ax.set_title(plabels[pi], fontsize=8)
        if pi % ncol == 0:
            ax.set_ylabel(SHORT.get(o["rows"], o["rows"]).replace("T_s", "$T_s$"), fontsize=8)
        if pi // ncol == nrow - 1 or pi + ncol >= len(pkeys):
            ax.set_xlabel(SHORT.get(o["cols"], o["cols"]).replace("H_p", "$H_p$"), fontsize=8)
    cb = fig.colorbar(im, ax=axes.ravel().tolist(), shrink=0.9)
    cb.set_label(f"{o['kpi_label']} [{o['unit']}]")
    title(fig, sweep, f"{o['kpi_label']} depending on $T_s$, $H_p$, $W_V$ (paper Fig. ctrl_analysis); magenta: the best "
          f"{o['best_fraction'] * 100:g} % ({n_best} runs, ≤ {threshold * scale:.3g} {o['unit']})")
    best = min(done, key=lambda c: c[o["kpi"]])
    worst = done[-1]
    numbers = {"rows_by": o["rows"], "cols_by": o["cols"], "panels_by": o["panels"], "panels": plabels,
               "kpi": o["kpi"], "best_fraction": o["best_fraction"], "best_count": n_best, "best_threshold": threshold,
               "best": [c for c in cells if c["best"]], "min": best, "max": worst, "cells": cells}
    if o["subset"] is not None:
        numbers["subset"] = subset_stats(sweep, fname, o, cells)
    return fig, numbers


def subset_stats(sweep, fname, o, cells):
    """The cells left after the /plot/subset exclusions (each {pointer: [values], ...}; a cell
    is excluded when it matches every pointer of one rule), e.g. the paper's 65 combinations."""
    rules = o["subset"].get("exclude", [])
    if not isinstance(rules, list) or not all(isinstance(r, dict) for r in rules):
        raise Fail(f"{sweep.resolved_path}: /matrix/plot/subset/exclude = {json.dumps(rules)}; expected a list of "
                   "{pointer: [values]} rules")

    def value(c, p):
        if p in c:
            return c[p]
        return c["panel_values"].get(p)

    kept = [c for c in cells if not any(all(value(c, p) in vs for p, vs in rule.items()) for rule in rules)]
    vals = [c[o["kpi"]] for c in kept if c[o["kpi"]] is not None]
    return {"label": o["subset"].get("label", ""), "exclude": rules, "cells": len(kept), "finished": len(vals),
            "max": max(vals) if vals else None, "mean": mean_or_none(vals),
            "below_limit": sum(v < o["subset"]["limit"] for v in vals) if "limit" in o["subset"] else None,
            "limit": o["subset"].get("limit")}


# ---------------------------------------------------------------------------------------
# rq_sweep: docs/method.md §4.3 "Sweep" (Sec. V-B, R/Q = 0.2).

def fig_rq_sweep(sweep, o, plt, np):
    """KPI1 against R/Q (log x) at constant q: the error falls with R/Q down to a threshold
    below which the loop loses stability; the paper takes R/Q = 0.2, just above it."""
    fname = "rq_sweep"
    sweep.need_kpi(fname, "kpi", o["kpi"])
    if o["r"] not in sweep.axes and o["q"] not in sweep.axes:
        sweep.need_axis(fname, "r", o["r"])
    pts = {}
    for r in sweep.runs:
        rv, qv = r.value(o["r"]), r.value(o["q"])
        if not isinstance(rv, (int, float)) or not isinstance(qv, (int, float)) or qv == 0:
            if not r.ok:
                continue  # not started, its q unknown: counted in the title, not placed on the axis
            raise Fail(f"{r.dir}: {o['r']} = {json.dumps(rv)}, {o['q']} = {json.dumps(qv)}; figure {fname} needs "
                       "scalar weights r and q != 0 (from the axes, else from the run's config)")
        pts.setdefault(rv / qv, []).append(r)
    points = []
    for ratio in sorted(pts):
        rs = pts[ratio]
        points.append({"r_over_q": ratio, "runs": len(rs), "finished": sum(r.ok for r in rs),
                       o["kpi"]: mean_or_none([r.kpi(o["kpi"]) for r in rs]),
                       "kpi2_s": mean_or_none([r.kpi("kpi2_s") for r in rs])})
    done = [p for p in points if p[o["kpi"]] is not None]
    best = min(done, key=lambda p: p[o["kpi"]])
    limit = (1 + o["margin"]) * best[o["kpi"]]
    stable_from = None
    for p in reversed(done):
        if p[o["kpi"]] > limit:
            break
        stable_from = p["r_over_q"]
    chosen = next((p for p in done if abs(p["r_over_q"] - o["chosen"]) <= 1e-9 * o["chosen"]), None) if o["chosen"] else None
    fig, ax = plt.subplots(figsize=(7.5, 4.4))
    x = np.array([p["r_over_q"] for p in points])
    y = np.array([np.nan if p[o["kpi"]] is None else p[o["kpi"]] * o["scale"] for p in points])
    ax.plot(x, y, "o-", color="k", ms=4, lw=1.2, label="clothmpc")
    ref = o["reference_points"]
    if ref:
        ax.plot([p[0] for p in ref], [p[1] * o["scale"] for p in ref], "s", mfc="none", color="tab:orange", ms=7,
                label=o["reference_label"])
    ax.plot([best["r_over_q"]], [best[o["kpi"]] * o["scale"]], "*", color="tab:green", ms=12,
            label=f"minimum {best[o['kpi']] * o['scale']:.4g} {o['unit']} at R/Q {best['r_over_q']:g}")
    if o["chosen"]:
        ax.axvline(o["chosen"], color="tab:blue", ls="--", lw=1, label=f"the paper's R/Q = {o['chosen']:g}")
    if stable_from is not None:
        ax.axvspan(stable_from, x.max(), color="tab:green", alpha=0.08, lw=0,
                   label=f"within {o['margin'] * 100:g} % of the minimum: R/Q ≥ {stable_from:g}")
    gap_marks(ax, [p["r_over_q"] for p in points if p[o["kpi"]] is None], plt)
    log_axis(ax, "x")
    if o["log_y"]:
        log_axis(ax)
    ax.set_xlabel("R/Q")
    ax.set_ylabel(f"KPI$_1$ [{o['unit']}]")
    ax.grid(True, which="both", lw=0.3)
    ax.legend(fontsize=7)
    title(fig, sweep, "KPI$_1$ against R/Q (docs/method.md §4.3 sweep; the paper's final R/Q = 0.2)")
    finish(fig)
    numbers = {"kpi": o["kpi"], "min": best[o["kpi"]], "r_over_q_at_min": best["r_over_q"], "margin": o["margin"],
               "stable_from_r_over_q": stable_from, "chosen_r_over_q": o["chosen"],
               "kpi_at_chosen": chosen[o["kpi"]] if chosen else None, "reference_points": ref, "points": points}
    return fig, numbers


# ---------------------------------------------------------------------------------------
# error_analysis: Figs. new_exps_err and new_exps_ydist (Sec. V-F).

SOURCES = (("a_mpc", "(a) MPC", "tab:blue"), ("b_robot", "(b) Cartesian ctrl + robot", "tab:red"),
           ("c_cloth_vision", "(c) cloth + vision", "gold"), ("d_total", "(d) total (ref - vision)", "0.3"),
           ("e_tracking", "(e) tracking (ref - y)", "tab:green"))


def read_log(path, np):
    with open(path) as f:
        header = f.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2, dtype=float)
    return {name: data[:, i] for i, name in enumerate(header)}


def split_from_log(run, corner, np):
    """The differences of Sec. V-F on one corner, per row and axis, as `clothmpc report`
    defines them: offset o = y - actual TCP at the first row; the vision signal put back at
    its capture time (each sample once). Returns t and {source: {axis: array}}."""
    path = os.path.join(run.dir, "log.csv")
    if not os.path.isfile(path):
        raise Fail(f"{run.dir}: no log.csv (a finished run has one)")
    try:
        log = read_log(path, np)
    except (OSError, ValueError) as e:
        raise Fail(f"{path}: cannot read ({e})")
    c = "L" if corner == "left" else "R"
    need = ["t_s"] + [f"{k}_{a}{c}_m" for k in ("ref", "y", "vis") for a in "xyz"] + \
        [f"tcp_{k}_{a}_m" for k in ("des", "act") for a in "xyz"]
    missing = [k for k in need if k not in log]
    if missing:
        raise Fail(f"{path}:1: no column \"{missing[0]}\"; figure error_analysis needs t_s, ref_*, y_*, vis_*, "
                   "tcp_des_*, tcp_act_*")
    t = log["t_s"]
    n = len(t)
    out = {k: {} for k, _, _ in SOURCES}
    for a in "xyz":
        ref, y = log[f"ref_{a}{c}_m"], log[f"y_{a}{c}_m"]
        des, act, held = log[f"tcp_des_{a}_m"], log[f"tcp_act_{a}_m"], log[f"vis_{a}{c}_m"]
        vis = held.copy()
        if "vis_capture_s" in log and n > 1:
            cap = log["vis_capture_s"]
            vis = np.full(n, np.nan)
            dt = (t[-1] - t[0]) / (n - 1)
            for r in range(n):
                if not np.isfinite(cap[r]) or (r > 0 and cap[r] == cap[r - 1]):
                    continue
                j = int(round((cap[r] - t[0]) / dt))
                if 0 <= j < n and abs(t[j] - cap[r]) <= 0.5 * dt:
                    vis[j] = held[r]
        off = y[0] - act[0]
        for k, v in (("a_mpc", ref - (des + off)), ("b_robot", des - act), ("c_cloth_vision", act + off - vis),
                     ("d_total", ref - vis), ("e_tracking", ref - y)):
            out[k][a] = v
    for k in out:
        out[k]["norm"] = np.sqrt(out[k]["x"] ** 2 + out[k]["y"] ** 2 + out[k]["z"] ** 2)
    return t, out


def fig_error_analysis(sweep, o, plt, np):
    """Sec. V-F: per run, the RMSE and max of each error source on one corner (stats_axis x, y,
    z or norm = |e|, as the paper's 1.7 / 1.7 / 4.1 cm), from the run's report.json when
    `clothmpc report` has been run on it (else from log.csv with the same definitions), and
    Fig. new_exps_ydist: the worst total error in split_axis (the paper: right corner, Y) split
    into (a) MPC, (b) Cartesian controller + robot and (c) cloth + vision at that instant."""
    fname = "error_analysis"
    corner, sa, xa = o["corner"], o["stats_axis"], o["split_axis"]
    if corner not in ("left", "right") or sa not in ("x", "y", "z", "norm") or xa not in ("x", "y", "z"):
        raise Fail(f"{sweep.resolved_path}: /matrix/plot: corner = {json.dumps(corner)}, stats_axis = {json.dumps(sa)}, "
                   f"split_axis = {json.dumps(xa)}; expected left|right, x|y|z|norm, x|y|z")
    runs = sweep.runs
    keys = [key_of(r, sweep.axes) for r in runs]
    check_labels(sweep, fname, "run_labels", o["run_labels"], len(runs))
    labels = [label(sweep.axes, k, o["run_labels"], i) + (f" seed {r.seed}" if len(set(keys)) < len(keys) else "")
              for i, (r, k) in enumerate(zip(runs, keys))]
    per_run = []
    for r, lab in zip(runs, labels):
        entry = {"run": lab, "hash": r.hash, "status": r.status}
        if not r.ok:
            per_run.append(entry)
            continue
        t, diffs = split_from_log(r, corner, np)
        stats = {}
        for key, _, _ in SOURCES:
            e = diffs[key][sa]
            e = e[np.isfinite(e)]
            stats[key] = {"rmse_m": float(np.sqrt(np.mean(e ** 2))) if e.size else None,
                          "max_m": float(np.max(np.abs(e))) if e.size else None, "rows": int(e.size)}
        source = "log.csv"
        report_path = os.path.join(r.dir, "report.json")
        if os.path.isfile(report_path):
            try:
                with open(report_path) as f:
                    rep = json.load(f)
                for key, _, _ in SOURCES:
                    d = rep["differences"][key][corner]["all"]
                    rm = d["rmse_norm_m"] if sa == "norm" else d["rmse_m"][sa]
                    mx = d["max_norm_m"] if sa == "norm" else d["max_abs_m"][sa]
                    mine = stats[key]
                    stats[key] = {"rmse_m": rm, "max_m": mx, "rows": d["rows_used"]}
                    # The two definitions must agree; a difference means one of them changed.
                    if mine["rmse_m"] is not None and rm is not None and abs(mine["rmse_m"] - rm) > 1e-9 + 1e-6 * rm:
                        entry.setdefault("report_mismatch", []).append(key)
                source = "report.json"
            except (OSError, ValueError, KeyError, TypeError) as e:
                raise Fail(f"{report_path}: not a clothmpc report ({e}); rerun clothmpc report {r.dir}")
        d = diffs["d_total"][xa]
        finite = np.isfinite(d)
        worst = None
        if finite.any():
            j = int(np.argmax(np.where(finite, np.abs(d), -1.0)))
            worst = {"t_s": float(t[j]), "axis": xa,
                     **{k: float(diffs[k][xa][j]) for k in ("a_mpc", "b_robot", "c_cloth_vision", "d_total", "e_tracking")}}
        entry.update({"source": source, "stats_axis": sa, "stats": stats, "worst_total": worst})
        per_run.append(entry)

    nr = len(per_run)
    paper = o["paper"] or {}
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.6), gridspec_kw={"width_ratios": [nr + bool(paper) + 1, nr + 2]})
    width = 0.8 / len(SOURCES)
    columns = [(e["run"], e.get("stats"), "") for e in per_run]
    if paper:  # the paper's numbers as one more column, hatched
        columns.append(("the paper (real robot)", {k: {"rmse_m": v[0], "max_m": v[1]} for k, v in paper.items()}, "//"))
    for i, (_, stats, hatch) in enumerate(columns):
        for si, (key, lab, colour) in enumerate(SOURCES):
            st = (stats or {}).get(key)
            if not st:
                continue
            pos = i - 0.4 + width * (si + 0.5)
            if st.get("max_m") is not None:
                ax1.bar(pos, st["max_m"] * 100, width * 0.9, color=colour, alpha=0.3, edgecolor=colour, hatch=hatch)
            if st.get("rmse_m") is not None:
                ax1.bar(pos, st["rmse_m"] * 100, width * 0.9, color=colour, hatch=hatch, edgecolor="w" if hatch else None,
                        label=lab if i == 0 else None)
                ax1.text(pos, st["rmse_m"] * 100, f"{st['rmse_m'] * 100:.1f}", ha="center", va="bottom", fontsize=6)
    for i, e in enumerate(per_run):
        if "stats" not in e:
            ax1.text(i, 0.02, f"not finished ({e['status']})", transform=ax1.get_xaxis_transform(), ha="center",
                     fontsize=7, color="0.3")
    ax1.set_xticks(range(len(columns)))
    ax1.set_xticklabels([c[0] for c in columns], fontsize=7)
    ax1.set_ylabel(f"{corner} lower corner, {'|e|' if sa == 'norm' else sa} [cm]")
    ax1.set_title("RMSE (solid, value printed) and max (light)", fontsize=8)
    lo, hi = ax1.get_ylim()
    ax1.set_ylim(lo, hi * 1.35)
    ax1.legend(fontsize=6, loc="upper left", ncol=2)
    ax1.grid(True, axis="y", lw=0.3)
    # The worst total error split into its sources, signed ((a) + (b) + (c) = (d) row by row).
    ws = o["paper_worst_split_m"]
    columns = [(e["run"], e.get("worst_total"), "") for e in per_run] + ([("the paper (real robot)", ws, "//")] if ws else [])
    for i, (_, w, hatch) in enumerate(columns):
        if not w:
            continue
        pos_b, neg_b = 0.0, 0.0
        for key, lab, colour in SOURCES[:3]:
            if w.get(key) is None:
                continue
            v = w[key] * 100
            ax2.bar(i, v, 0.5, bottom=pos_b if v >= 0 else neg_b, color=colour, hatch=hatch, edgecolor="w" if hatch else None,
                    label=lab if i == 0 else None)
            if v >= 0:
                pos_b += v
            else:
                neg_b += v
        if w.get("d_total") is not None:
            ax2.plot([i - 0.3, i + 0.3], [w["d_total"] * 100] * 2, color="k", lw=2, label="(d) total" if i == 0 else None)
        if "t_s" in w:
            ax2.text(i + 0.27, w["d_total"] * 100, f"t {w['t_s']:.2f} s", fontsize=6, va="center")
    ax2.axhline(0, color="k", lw=0.5)
    ax2.set_xticks(range(len(columns)))
    ax2.set_xticklabels([c[0] for c in columns], fontsize=7)
    ax2.set_title(f"the worst total error in {xa}, split (Fig. new_exps_ydist)", fontsize=8)
    ax2.set_ylabel(f"{xa} [cm]")
    lo, hi = ax2.get_ylim()
    ax2.set_ylim(lo, hi * 1.25)
    ax2.legend(fontsize=6, loc="upper left", ncol=2)
    ax2.grid(True, axis="y", lw=0.3)
    title(fig, sweep, f"Error sources, {corner} lower corner (paper Sec. V-F)")
    finish(fig)
    numbers = {"corner": corner, "stats_axis": sa, "split_axis": xa, "paper": paper, "paper_worst_split_m": ws,
               "runs_split": per_run}
    return fig, numbers


# ---------------------------------------------------------------------------------------
# The figures and their options (defaults); /plot in the matrix overrides any of them.

BARS = {"group_labels": None, "series_labels": None, "rotate_labels": 0}

FIGURES = {
    "hp_analysis": (fig_hp_analysis, {
        "x": "/controller/horizon_steps", "kpi_error": "kpi1_m", "kpi_time": "kpi2_s", "ts_s": None,
        "error_margin": 0.1, "log_error": True, "log_time": False, "paper_window_hp": [11, 16]}),
    "model_sizes": (fig_model_sizes, dict(BARS, **{
        "groups": ["/reference/trajectory", "/controller/ts_s", "/controller/horizon_steps"], "series": ["/com", "/bsom"],
        "panels": [KPI1_CM, dict(KPI2_MS, log=True)]})),
    "control_analysis": (fig_control_analysis, {
        "rows": "/controller/ts_s", "cols": "/controller/horizon_steps",
        "panels": ["/observer/vision_weight", "/observer/filter/alpha"], "panel_labels": None, "kpi": "kpi1_m",
        "kpi_label": "KPI$_1$", "scale": 100.0, "unit": "cm", "best_fraction": 0.1, "log_colour": False,
        "colormap": "viridis", "subset": None}),
    "filters": (fig_filters, dict(BARS, **{
        "groups": ["/observer/filter"], "series": [], "rotate_labels": 30, "kpi1_limit_m": 0.06,
        "panels": [dict(KPI1_MM, zero=False, fmt="{:.2f}"), KPI2_MS]})),
    "rq_sweep": (fig_rq_sweep, {
        "r": "/controller/r", "q": "/controller/q", "kpi": "kpi1_m", "scale": 1e3, "unit": "mm", "log_y": True,
        "margin": 0.1, "chosen": 0.2, "reference_points": None, "reference_label": "the authors"}),
    "som_sizes": (fig_som_sizes, dict(BARS, **{
        "groups": ["/com/n_rows", "/bsom/n_rows"], "series": ["/som/n_rows"],
        "panels": [KPI1_MM, dict(KPI2_MS, log=True)]})),
    "disturbances": (fig_disturbances, dict(BARS, **{
        "groups": ["/disturbances/camera_block", "/disturbances/push"], "series": [],
        "panels": [KPI1_MM, {"stack": ["feedback_accepted", "feedback_far", "feedback_late", "vision_unusable"],
                             "labels": ["accepted", "far (discarded)", "late (discarded)", "unusable (NaN mesh)"],
                             "label": "vision samples", "unit": ""}]})),
    "error_analysis": (fig_error_analysis, {
        "corner": "right", "stats_axis": "norm", "split_axis": "y", "run_labels": None, "paper": None,
        "paper_worst_split_m": None}),
    "solvers": (fig_solvers, dict(BARS, **{
        "groups": ["/solver"], "series": ["/controller/parametrisation"], "kpi1_reference_m": 0.0011856,
        "panels": [dict(KPI1_MM, fmt="{:.5g}", hline_m=0.0011856, hline_label="the authors' 1.1856 mm"),
                   dict(KPI2_MS, log=True, ts_line=True),
                   {"kpi": "fallback_steps", "label": "fallback steps", "unit": "", "fmt": "{:.0f}"}]})),
}


def options(sweep, figure, plot):
    fn, defaults = FIGURES[figure]
    o = json.loads(json.dumps(defaults))
    for k, v in plot.items():
        if k == "figure":
            continue
        if k not in defaults:
            raise Fail(f"{sweep.resolved_path}: /matrix/plot/{k} = {json.dumps(v)}; unknown option of figure {figure}; "
                       f"allowed: {', '.join(sorted(defaults))}")
        d = defaults[k]
        if d is not None and v is not None and not isinstance(v, type(d)) and not (
                isinstance(d, float) and isinstance(v, int) and not isinstance(v, bool)):
            raise Fail(f"{sweep.resolved_path}: /matrix/plot/{k} = {json.dumps(v)}; expected {type(d).__name__} "
                       f"like the default {json.dumps(d)}")
        o[k] = v
    return fn, o


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("sweep_dir", nargs="?")
    ap.add_argument("--figure")
    ap.add_argument("--out")
    ap.add_argument("--list", action="store_true", help="print the known figures, one a line")
    args = ap.parse_args(argv)
    if args.list:
        print("\n".join(sorted(FIGURES)))
        return 0
    if not args.sweep_dir:
        print("sweep_plot.py: give SWEEP_DIR (or --list)", file=sys.stderr)
        return EXIT_BAD_INPUT
    known = ", ".join(sorted(FIGURES))
    try:
        sweep = Sweep(args.sweep_dir)
        figure = args.figure or sweep.plot.get("figure")
        if not figure:
            raise Fail(f"{sweep.resolved_path}: /matrix/plot/figure is missing; give --figure NAME "
                       f"or add \"plot\": {{\"figure\": ...}} to the matrix; known figures: {known}")
        if figure not in FIGURES:
            where = "--figure" if args.figure else f"{sweep.resolved_path}: /matrix/plot/figure"
            raise Fail(f"{where} = \"{figure}\"; unknown figure; known figures: {known}")
        # Options of another figure in /plot mean nothing to the one asked for with --figure.
        plot = sweep.plot if not args.figure or sweep.plot.get("figure") in (None, args.figure) else {}
        fn, o = options(sweep, figure, plot)
        if not sweep.finished():
            c = sweep.counts()
            raise Fail(f"{args.sweep_dir}: no finished runs ({c['failed']} failed, {c['pending']} pending of "
                       f"{c['total']}); nothing to plot")
        out = args.out or args.sweep_dir
        if os.path.exists(out) and not os.path.isdir(out):
            raise Fail(f"--out {out}: exists and is not a folder")
    except Fail as e:
        print(e, file=sys.stderr)
        return EXIT_BAD_INPUT
    try:
        import numpy as np
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as e:
        print(f"clothmpc plot: {sys.executable} cannot import {e.name} (Debian: apt-get install python3-numpy "
              "python3-matplotlib, or set $CLOTHMPC_PYTHON to a Python that has them)", file=sys.stderr)
        return EXIT_MISSING_MODULE
    try:
        fig, numbers = fn(sweep, o, plt, np)
    except Fail as e:
        print(e, file=sys.stderr)
        return EXIT_BAD_INPUT
    c = sweep.counts()
    doc = {"format": PLOT_FORMAT, "figure": figure, "sweep_dir": os.path.abspath(args.sweep_dir),
           "matrix_file": sweep.matrix_file, "name": sweep.name, "runs": c,
           "not_finished": [{"index": r.index, "hash": r.hash, "status": r.status, "point": r.point}
                            for r in sweep.runs if not r.ok],
           "options": o}
    doc.update(numbers)
    os.makedirs(out, exist_ok=True)
    base = os.path.join(out, figure)
    save_atomically(lambda f: fig.savefig(f, format="png", dpi=PNG_DPI), base + ".png")
    save_atomically(lambda f: fig.savefig(f, format="pdf"), base + ".pdf")
    text = json.dumps(doc, indent=2, allow_nan=False, default=float) + "\n"
    save_atomically(lambda f: f.write(text.encode()), base + ".json")
    plt.close(fig)
    print(f"{figure}: {sweep.count_text()}; wrote {base}.png, {base}.pdf, {base}.json")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
