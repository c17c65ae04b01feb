#!/usr/bin/env python3
"""A real closed-loop run of the data pack (closed_loop/<session>/<run>/) as a canonical
recording for `clothmpc diagnose` (README "Recordings"), with the command and the measured arm.

usage: closed_loop_recording.py RUN_DIR OUT_DIR [--ts S]

mesh.csv  the vision state som_state_4x4.csv (world frame, 4x4, canonical order): consecutive
          duplicates dropped (the topic repeats a mesh until the next one, about 10 Hz), then
          linearly resampled at the run's Ts (or --ts) from the first u_tcp stamp on
grasp.csv the MPC's command u_tcp.csv as upper corners through the rigid 0.30 m bar
          (data pack README "u_TCP semantics": mid = p - 0.09 Z_L, u_l,r = mid -/+ 0.15 X_L,
          X_L = 2nd column, Z_L = -3rd column of R(q))
tcp.csv   the measured TCP (libbarrett_link_tcp), t, x, y, z, qx, qy, qz, qw
Times are seconds from the first u_tcp stamp. Nothing of the pack is copied into the project:
OUT_DIR is the user's. Exit status 0 ok, 2 bad input, 3 numpy missing.
"""
import json
import os
import sys


def main(argv):
    if len(argv) not in (2, 4) or (len(argv) == 4 and argv[2] != "--ts"):
        print("usage: closed_loop_recording.py RUN_DIR OUT_DIR [--ts S]", file=sys.stderr)
        return 2
    try:
        import numpy as np
    except ImportError as e:
        print(f"closed_loop_recording.py: {e}; install python3-numpy", file=sys.stderr)
        return 3
    run, out = argv[0], argv[1]
    for f in ("u_tcp.csv", "tcp.csv", "som_state_4x4.csv"):
        if not os.path.isfile(os.path.join(run, f)):
            print(f"{run}: no {f} (a closed_loop/<session>/<run> folder of the data pack)", file=sys.stderr)
            return 2
    load = lambda f: np.loadtxt(os.path.join(run, f), delimiter=",", skiprows=1, ndmin=2)
    u, tcp, s = load("u_tcp.csv"), load("tcp.csv"), load("som_state_4x4.csv")
    t0 = u[0, 1]
    ts = float(argv[3]) if len(argv) == 4 else round(float(np.median(np.diff(u[:, 1]))) * 1e-9, 3)
    # Commanded corners from the TCP pose.
    def corners(p, q):
        x, y, z, w = q
        R = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                      [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                      [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
        XL, ZL = R[:, 1], -R[:, 2]
        mid = p - 0.09 * ZL
        return np.concatenate([mid - 0.15 * XL, mid + 0.15 * XL])
    tu = (u[:, 1] - t0) * 1e-9
    grasp = np.array([corners(r[3:6], r[6:10]) for r in u])
    # Vision states: positions only, consecutive duplicates dropped.
    n = 16
    pos = s[:, 4:4 + 3 * n]
    keep = np.concatenate([[True], np.any(np.abs(np.diff(pos, axis=0)) > 0, axis=1)])
    tm, pm = (s[keep, 1] - t0) * 1e-9, pos[keep]
    tm, idx = np.unique(tm, return_index=True)
    pm = pm[idx]
    start, end = max(0.0, tm[0]), min(tm[-1], tu[-1])
    t = np.arange(0, int(np.floor((end - start) / ts)) + 1) * ts + start
    mesh = np.stack([np.interp(t, tm, pm[:, c]) for c in range(3 * n)], axis=1)
    tt = (tcp[:, 1] - t0) * 1e-9
    tt, first = np.unique(tt, return_index=True)  # the topic repeats a stamp now and then
    tcp = tcp[first]
    ok = (tt >= start - 1.0) & (tt <= end + 1.0)
    os.makedirs(out, exist_ok=True)
    t_rel = t - start  # frame 0 at t = 0; the command and the arm on the same clock
    def write(name, header, rows):
        tmp = os.path.join(out, "." + name + ".tmp")
        with open(tmp, "w") as f:
            f.write(",".join(header) + "\n")
            for r in rows:
                f.write(",".join(repr(float(v)) for v in r) + "\n")
        os.replace(tmp, os.path.join(out, name))
    write("mesh.csv", ["t_s"] + [f"{a}{k}" for a in "xyz" for k in range(n)], np.column_stack([t_rel, mesh]))
    write("grasp.csv", ["t_s", "xL", "yL", "zL", "xR", "yR", "zR"], np.column_stack([tu - start, grasp]))
    write("tcp.csv", ["t_s", "x", "y", "z", "qx", "qy", "qz", "qw"], np.column_stack([tt[ok] - start, tcp[ok, 3:10]]))
    meta = {"format": "clothmpc-recording/1", "n_rows": 4, "n_cols": 4, "frame": "world", "units": "m, s",
            "frames": int(len(t)), "source": "data pack closed_loop " + os.path.basename(os.path.normpath(run)),
            "processing": [f"som_state_4x4 duplicates dropped, resampled at {ts} s", "u_tcp -> corners (0.30 m bar, 0.09 m)"]}
    tmp = os.path.join(out, ".meta.json.tmp")
    with open(tmp, "w") as f:
        json.dump(meta, f, indent=2)
    os.replace(tmp, os.path.join(out, "meta.json"))
    print(f"{out}: {len(t)} frames 4x4 at {ts} s, {len(u)} commands, {int(ok.sum())} TCP samples")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
