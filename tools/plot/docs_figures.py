#!/usr/bin/env python3
"""Draws the two diagrams of the docs: the control scheme (the paper's Fig. control_scheme, one
control step with the package or plug-in of each block) and the package dependencies.

  tools/plot/docs_figures.py [OUT_DIR]     (default docs/figures)

Writes control_scheme.png and packages.png (atomically). Needs matplotlib.
"""
import os
import sys
import tempfile

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.patches import FancyArrowPatch, FancyBboxPatch  # noqa: E402

CORE, PLUGIN, HOST = "#cfe8cf", "#f2cfd6", "#cddcee"


def box(ax, x, y, w, h, title, where, colour):
    ax.add_patch(FancyBboxPatch((x, y), w, h, boxstyle="round,pad=0.02,rounding_size=0.08",
                                fc=colour, ec="#333333", lw=1.2))
    ax.text(x + w / 2, y + h * 0.62, title, ha="center", va="center", fontsize=11,
            weight="bold")
    ax.text(x + w / 2, y + h * 0.28, where, ha="center", va="center", fontsize=8.5,
            family="monospace", color="#333333")


def arrow(ax, start, end, label=None, rad=0.0, label_offset=(0, 0.12)):
    ax.add_patch(FancyArrowPatch(start, end, arrowstyle="-|>", mutation_scale=14, lw=1.3,
                                 color="#222222", connectionstyle=f"arc3,rad={rad}"))
    if label:
        ax.text((start[0] + end[0]) / 2 + label_offset[0], (start[1] + end[1]) / 2 + label_offset[1],
                label, ha="center", va="bottom", fontsize=8, color="#444444")


def save(fig, path):
    with tempfile.NamedTemporaryFile(dir=os.path.dirname(path) or ".", suffix=".png",
                                     delete=False) as tmp:
        fig.savefig(tmp.name, dpi=130, bbox_inches="tight")
    os.replace(tmp.name, path)
    plt.close(fig)


def control_scheme(path):
    fig, ax = plt.subplots(figsize=(13, 4.6))
    ax.set_xlim(0, 13)
    ax.set_ylim(0, 4.6)
    ax.axis("off")
    w, h, y = 1.6, 1.0, 2.6
    blocks = [("reference", "core/reference", CORE), ("MPC", "core/mpc + solver/*", CORE),
              ("guard", "host/runner", HOST), ("robot", "robot/*", PLUGIN),
              ("SOM (cloth)", "model/* + effect/*", PLUGIN), ("sensor", "sensor/*", PLUGIN)]
    xs = [0.2 + i * 2.13 for i in range(len(blocks))]
    for x, (title, where, colour) in zip(xs, blocks):
        box(ax, x, y, w, h, title, where, colour)
    labels = ["r_k … r_k+Hp", "u_0 (local → world)", "corners", "actual grasp", "cloth state"]
    for i, label in enumerate(labels):  # the labels above the row, clear of the boxes
        arrow(ax, (xs[i] + w, y + h / 2), (xs[i + 1], y + h / 2), label,
              label_offset=(0, h / 2 + 0.12))
    # Feedback: sensor → vision chain → observer → MPC.
    box(ax, xs[5], 0.6, w, h, "vision chain", "core/vision", CORE)
    box(ax, xs[3] - 0.45, 0.6, w + 0.9, h, "observer", "observer/* (B-SOM, EMA…)", PLUGIN)
    arrow(ax, (xs[5] + w / 2, y), (xs[5] + w / 2, 0.6 + h), "raw meshes, late", label_offset=(0.55, 0))
    arrow(ax, (xs[5], 0.6 + h / 2), (xs[3] + w + 0.45, 0.6 + h / 2), "world mesh + stamp")
    arrow(ax, (xs[3] - 0.45, 0.6 + h / 2), (xs[1] + w / 2, y), "x_k|k (reduced to the COM)",
          rad=-0.25, label_offset=(-0.6, -0.45))
    arrow(ax, (xs[3] + w / 2, y), (xs[3] + w / 2, 0.6 + h), "applied input", label_offset=(0.5, 0))
    ax.text(0.2, 4.2, "One control step (t_k = k·Ts), as host/runner runs it; the paper's Fig. "
            "control_scheme", fontsize=11)
    for i, (colour, name) in enumerate([(CORE, "core package"), (HOST, "host package"),
                                        (PLUGIN, "plug-in (dlopen)")]):
        ax.add_patch(FancyBboxPatch((0.25 + i * 2.2, 0.15), 0.3, 0.25, boxstyle="round,pad=0.01",
                                    fc=colour, ec="#333333"))
        ax.text(0.65 + i * 2.2, 0.27, name, va="center", fontsize=9)
    save(fig, path)


def packages(path):
    fig, ax = plt.subplots(figsize=(12, 6.6))
    ax.set_xlim(0, 12)
    ax.set_ylim(0, 6.6)
    ax.axis("off")
    w, h = 1.7, 0.72
    pos = {
        "plugins/*": (8.3, 5.25, PLUGIN),
        "host/app": (2.3, 5.25, HOST), "host/diagnose": (0.3, 4.1, HOST),
        "host/sweep": (2.3, 4.1, HOST), "host/learning": (4.3, 4.1, HOST), "host/sim_vs_real": (5.3, 5.25, HOST),
        "host/report": (6.3, 4.1, HOST), "host/view": (8.3, 4.1, HOST), "host/ros_sim": (10.1, 4.1, HOST),
        "host/runner": (2.3, 2.9, HOST), "host/loader": (5.0, 2.9, HOST),
        "core/learn": (0.3, 1.6, CORE), "core/mpc": (2.3, 1.6, CORE),
        "core/vision": (4.3, 1.6, CORE), "core/recording": (6.3, 1.6, CORE),
        "core/config": (8.3, 1.6, CORE), "core/reference": (10.1, 1.6, CORE),
        "core/mesh": (3.3, 0.3, CORE), "core/sdk": (7.3, 0.3, CORE),
        "core/common": (5.3, 0.3, CORE), "core/plugin_kit": (10.1, 2.9, CORE),
        "core/ros_msgs": (9.3, 0.3, CORE),
    }
    for name, (x, y, colour) in pos.items():
        box(ax, x, y, w, h, name, "", colour)

    def centre(name, side):
        x, y, _ = pos[name]
        return {"top": (x + w / 2, y + h), "bottom": (x + w / 2, y)}[side]
    edges = [("plugins/*", "core/sdk"), ("plugins/*", "core/mesh"), ("plugins/*", "core/plugin_kit"),
             ("plugins/*", "core/ros_msgs"), ("core/plugin_kit", "core/sdk"), ("host/ros_sim", "core/ros_msgs"), ("host/app", "host/runner"),
             ("host/app", "host/diagnose"), ("host/diagnose", "host/runner"),
             ("host/app", "host/sweep"), ("host/app", "host/learning"), ("host/app", "host/sim_vs_real"),
             ("host/app", "host/report"), ("host/sweep", "host/runner"), ("host/learning", "host/runner"),
             ("host/learning", "core/learn"), ("host/sim_vs_real", "host/runner"), ("host/sim_vs_real", "host/report"),
             ("host/report", "host/runner"), ("host/report", "core/mesh"),
             ("host/app", "host/view"), ("host/view", "host/runner"), ("host/view", "core/ros_msgs"),
             ("host/view", "core/recording"), ("core/config", "core/sdk"),
             ("host/ros_sim", "host/runner"), ("host/runner", "host/loader"),
             ("host/runner", "core/mpc"), ("host/runner", "core/vision"),
             ("host/runner", "core/recording"), ("host/runner", "core/config"),
             ("host/runner", "core/reference"), ("host/diagnose", "core/learn"),
             ("host/loader", "core/sdk"), ("core/mpc", "core/sdk"),
             ("core/mpc", "core/mesh"), ("core/vision", "core/mesh"),
             ("core/recording", "core/mesh")]
    def ends(a, b):
        # Two packages of one row: side to side; else from the bottom of the user to the top.
        (xa, ya, _), (xb, yb, _) = pos[a], pos[b]
        if ya == yb:
            return ((xa + w, ya + h / 2), (xb, yb + h / 2)) if xa < xb else ((xa, ya + h / 2), (xb + w, yb + h / 2))
        return centre(a, "bottom"), centre(b, "top")
    for a, b in edges:
        ax.add_patch(FancyArrowPatch(*ends(a, b), arrowstyle="-|>",
                                     mutation_scale=11, lw=0.9, color="#555555"))
    ax.text(0.3, 6.35, "Packages: an arrow points at what a package uses; none points up "
            "(core never uses host; a plug-in only the SDK, the kit, the mesh helpers and the ROS messages;\n"
            "every package uses core/common)", fontsize=10.5)
    save(fig, path)


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else os.path.join(
        os.path.dirname(os.path.abspath(__file__)), "..", "..", "docs", "figures")
    os.makedirs(out, exist_ok=True)
    control_scheme(os.path.join(out, "control_scheme.png"))
    packages(os.path.join(out, "packages.png"))
    print(f"wrote {os.path.join(out, 'control_scheme.png')}, {os.path.join(out, 'packages.png')}")


if __name__ == "__main__":
    main()
