#!/usr/bin/env python3
"""The figure of `clothmpc diagnose` (docs/discrepancy.md: locate, name, show the gap shrink).

usage: diagnose_plot.py DIAGNOSIS_DIR

Four panels from the files `clothmpc diagnose` wrote: (a) the base model's residual |r| per
node and frame (first recording, round 1), nodes bottom row first; (b) the swing's power
spectra, measured vs model, and the residual's, per round; (c) the lag curve (velocity
cross-correlation of measured vs model) per round, > 0 = the measurement trails the model;
(d) the held-out RMSE before and after, whole mesh and lower corners, per recording.
Writes DIAGNOSIS_DIR/diagnosis.png and diagnosis.pdf, each atomically.

Exit status: 0 ok, 2 bad input, 3 numpy or matplotlib cannot be imported.
"""
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from atomic_io import save_atomically  # noqa: E402

EXIT_BAD_INPUT = 2
EXIT_MISSING_MODULE = 3


def table(path, np):
    with open(path) as f:
        header = f.readline().strip().split(",")
    return header, np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2, dtype=float)


def main(argv):
    if len(argv) != 1:
        print("usage: diagnose_plot.py DIAGNOSIS_DIR", file=sys.stderr)
        return EXIT_BAD_INPUT
    d = argv[0]
    path = os.path.join(d, "diagnosis.json")
    if not os.path.isfile(path):
        print(f"{d}: no diagnosis.json (clothmpc diagnose writes it)", file=sys.stderr)
        return EXIT_BAD_INPUT
    try:
        import numpy as np
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as e:
        print(f"diagnose_plot.py: {e}; install python3-matplotlib", file=sys.stderr)
        return EXIT_MISSING_MODULE
    with open(path) as f:
        diag = json.load(f)
    rounds = [r["round"] for r in diag["rounds"]]
    fig, ax = plt.subplots(2, 2, figsize=(13, 8.5))
    # (a) heat map.
    a = ax[0][0]
    if rounds:
        _, h = table(os.path.join(d, "round1_heatmap.csv"), np)
        im = a.imshow(1e3 * h[:, 1:].T, aspect="auto", origin="lower", cmap="magma",
                      extent=[h[0, 0], h[-1, 0], -0.5, h.shape[1] - 1.5])
        fig.colorbar(im, ax=a, label="|r| [mm]")
    a.set_xlabel("t [s]")
    a.set_ylabel("node (row-major, bottom row first)")
    a.set_title("(a) base model residual per node (" + diag["recordings"][0]["recording"] + ")")
    # (b) spectra.
    b = ax[0][1]
    for k in rounds:
        _, s = table(os.path.join(d, f"round{k}_spectra.csv"), np)
        if k == rounds[0]:
            b.semilogy(s[:, 0], s[:, 1], "k", label="measured swing")
        b.semilogy(s[:, 0], s[:, 2], label=f"model swing, round {k}")
        b.semilogy(s[:, 0], s[:, 3], ":", label=f"residual, round {k}")
    b.set_xlabel("frequency [Hz]")
    b.set_ylabel("power [m² (arb.)]")
    b.set_title("(b) swing (lower - upper corners) and residual spectra")
    b.legend(fontsize=7)
    # (c) lag curves.
    c = ax[1][0]
    for k in rounds:
        _, g = table(os.path.join(d, f"round{k}_lag.csv"), np)
        c.plot(1e3 * g[:, 0], g[:, 1], label=f"round {k}: peak {1e3 * diag['rounds'][k - 1]['located']['lag_s']:+.1f} ms")
    c.axvline(0, color="0.6", lw=0.8)
    c.set_xlabel("lag [ms] (> 0: measurement trails the model)")
    c.set_ylabel("velocity cross-correlation")
    c.set_title("(c) lag of the measurement against the model")
    c.legend(fontsize=8)
    # (d) before / after.
    e = ax[1][1]
    before, after = diag["heldout_rmse_before_m"], diag["heldout_rmse_after_m"]
    names = [p["recording"] for p in before["per_recording"]] + ["all"]
    mesh_b = [p["mesh"] for p in before["per_recording"]] + [before["mesh"]]
    mesh_a = [p["mesh"] for p in after["per_recording"]] + [after["mesh"]]
    cor_b = [p["lower_corners"] for p in before["per_recording"]] + [before["lower_corners"]]
    cor_a = [p["lower_corners"] for p in after["per_recording"]] + [after["lower_corners"]]
    x = np.arange(len(names))
    w = 0.2
    for i, (vals, lab) in enumerate([(mesh_b, "mesh before"), (mesh_a, "mesh after"),
                                     (cor_b, "lower corners before"), (cor_a, "lower corners after")]):
        e.bar(x + (i - 1.5) * w, 1e3 * np.array(vals, dtype=float), w, label=lab)
    e.set_xticks(x)
    e.set_xticklabels(names, rotation=20, fontsize=7)
    e.set_ylabel("held-out RMSE [mm]")
    e.set_title("(d) " + diag["verdict"])
    e.legend(fontsize=8)
    fig.tight_layout()
    for ext in ("png", "pdf"):
        save_atomically(lambda f, ext=ext: fig.savefig(f, format=ext, dpi=110), os.path.join(d, "diagnosis." + ext))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
