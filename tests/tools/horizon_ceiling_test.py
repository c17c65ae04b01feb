#!/usr/bin/env python3
"""tools/horizon_ceiling on recordings made here, with a camera's irregular frame times and
noise: a pendulum-like cloth (its lower corners lag and swing, a linear response to the grasp)
is predicted much better than by the rigid baseline; a cloth that moves rigidly with its grasp
leaves nothing to predict, and the tool says so; open loop (the grasp alone) the swing is still
predicted; a cloth whose lower corners rise with the square of their swing is predicted better
by the kernel map than by the linear one; bad input is one line, exit 2, nothing written.
"""
import json
import math
import os

import numpy as np

import tool_test_support

# Open loop the map sees one second of the grasp; the swing decays in 1/(zeta w) = 1.3 s, so part
# of it is older than that (measured: 0.59).
OPEN_LOOP_SKILL = 0.4


def write_recording(folder, t, lower, upper):
    """A 2 x 2 canonical recording: row 0 the lower corners, row 1 the grasped ones."""
    os.makedirs(folder, exist_ok=True)
    nodes = [lower[:, 0:3], lower[:, 3:6], upper[:, 0:3], upper[:, 3:6]]
    with open(os.path.join(folder, "meta.json"), "w") as f:
        json.dump({"format": "clothmpc-recording/1", "frame": "world", "frames": len(t), "n_rows": 2, "n_cols": 2,
                   "units": "m, s", "source": "horizon_ceiling_test"}, f)
    header = ["t_s"] + ["%s%d" % (a, k) for a in "xyz" for k in range(4)]
    rows = [[t[i]] + [nodes[k][i, a] for a in range(3) for k in range(4)] for i in range(len(t))]
    np.savetxt(os.path.join(folder, "mesh.csv"), np.array(rows), delimiter=",", header=",".join(header), comments="",
               fmt="%.9g")


# A lower corner that rises by RISE_PER_M2 |s|^2 when its swing is s [m] (a pendulum rises by
# |s|^2 / 2L; this one, exaggerated, so that the rise is centimetres as the swing is).
RISE_PER_M2 = 20.0


def pendulum(seed, rigid=False, duration_s=20.0, rise_only=False):
    """The grasp translates along a smooth random path; each lower corner hangs 0.3 m below and
    swings horizontally as a damped pendulum driven by the grasp's acceleration (0.8 Hz, damping
    ratio 0.15). Seen at frame times jittered 40-60 ms with 1 mm of noise. With rise_only, the
    lower corners keep their horizontal place and rise by RISE_PER_M2 |swing|^2 instead: a
    response even in the swing, which a linear map of the grasp's motion predicts only through the
    rise it sees now."""
    rng = np.random.default_rng(seed)
    dt = 1e-3
    ts = np.arange(0, duration_s, dt)
    path = np.zeros((len(ts), 3))
    for a in range(3):
        for _ in range(3):
            f, amp, ph = rng.uniform(0.15, 0.7), rng.uniform(0.01, 0.04), rng.uniform(0, 2 * math.pi)
            path[:, a] += amp * (np.sin(2 * math.pi * f * ts + ph) - math.sin(ph))
    acc = np.gradient(np.gradient(path, dt, axis=0), dt, axis=0)
    w, zeta = 2 * math.pi * 0.8, 0.15
    z, v = np.zeros(3), np.zeros(3)
    swing = np.zeros_like(path)
    for i in range(len(ts)):
        a = -w * w * z - 2 * zeta * w * v - acc[i]
        a[2] = 0.0  # horizontal swing only
        v = v + dt * a
        z = z + dt * v
        swing[i] = z
    if rigid:
        swing[:] = 0.0
    if rise_only:
        rise = RISE_PER_M2 * np.sum(swing ** 2, 1)
        swing[:] = 0.0
        swing[:, 2] = rise
    frames = [0.0]
    while frames[-1] < duration_s - 0.1:
        frames.append(frames[-1] + rng.uniform(0.04, 0.06))
    idx = np.minimum((np.array(frames) / dt).astype(int), len(ts) - 1)
    left0, right0 = np.array([-0.15, -0.4, 0.5]), np.array([0.15, -0.4, 0.5])
    drop = np.array([0.0, 0.0, -0.3])
    up = np.hstack([left0 + path[idx], right0 + path[idx]])
    low = np.hstack([left0 + drop + path[idx] + swing[idx], right0 + drop + path[idx] + swing[idx]])
    if not rigid:
        low = low + rng.normal(0, 1e-3, low.shape)
        up = up + rng.normal(0, 1e-3, up.shape)
    return np.array(frames), low, up


run = tool_test_support.run_tool


class HorizonCeiling(tool_test_support.ToolTest):
    def session(self, name, seeds, rigid=False, rise_only=False):
        d = os.path.join(self.work, name)
        for s in seeds:
            write_recording(os.path.join(d, "rec%d" % s), *pendulum(s, rigid, rise_only=rise_only))
        return d

    def swing(self, *flags):
        """The tool on six swinging training recordings and three held out: (result, stdout)."""
        train, held = self.session("train", range(1, 7)), self.session("held", range(11, 14))
        out = os.path.join(self.work, "ceiling.json")
        p = run("--train", train, "--held-out", "swing=" + held, "--out", out, *flags)
        self.assertEqual(p.returncode, 0, p.stderr)
        with open(out) as f:
            return json.load(f), p.stdout

    def test_a_swinging_cloth_is_predicted_far_better_than_rigid(self):
        r, stdout = self.swing("--groups")
        s = r["held_out"]["swing"]
        self.assertEqual(s["recordings"], 3)
        self.assertGreater(s["rigid_m"], 0.01, "the swing must be worth predicting")
        self.assertGreater(s["skill"], 0.6, stdout)
        self.assertEqual(s["beats_rigid"], 3)
        # The grasp's motion over the window drives the swing: it predicts part of it alone, and
        # every group leaves the rest to the others (no group alone does as well as all).
        self.assertGreater(s["groups"]["upper corners over the window"]["alone"], 0.3, stdout)
        for label, g in s["groups"].items():
            self.assertLess(g["alone"], s["skill"], label)
        self.assertIn("swing", stdout)

    def test_the_whole_mesh_as_features_keeps_the_swing_predicted(self):
        # The 2 x 2 recordings' "sub-mesh" repeats their four nodes: 96 more features, the same
        # information, still a swing predicted far better than rigid.
        r, stdout = self.swing("--mesh-features")
        self.assertTrue(r["mesh_features"])
        self.assertEqual(r["features"], 60 + 96)
        self.assertGreater(r["held_out"]["swing"]["skill"], 0.6, stdout)

    def test_open_loop_the_grasp_alone_predicts_the_swing(self):
        r, stdout = self.swing("--open-loop")
        self.assertEqual(r["score"], "open loop")
        self.assertEqual(r["ridge_from"], "cv")
        s = r["held_out"]["swing"]
        self.assertGreater(s["rigid_m"], 0.01)
        self.assertGreater(s["skill"], OPEN_LOOP_SKILL, stdout)

    def test_frames_whose_grasped_edge_collapsed_are_left_out(self):
        # Held-out recordings seen edge-on from 8 to 12 s: the measured upper corners 0.15 m apart
        # instead of 0.30 (tools/frames_at_grasp_width), the lower ones with them.
        train = self.session("train", range(1, 7))
        held = os.path.join(self.work, "held")
        for seed in range(11, 14):
            t, low, up = pendulum(seed)
            span = (t >= 8.0) & (t <= 12.0)
            for m in (low, up):
                mid = 0.5 * (m[span, 0:3] + m[span, 3:6])
                m[span, 0:3] = mid + 0.5 * (m[span, 0:3] - mid)
                m[span, 3:6] = mid + 0.5 * (m[span, 3:6] - mid)
            write_recording(os.path.join(held, "rec%d" % seed), t, low, up)
        out = os.path.join(self.work, "c.json")
        results = {}
        for edge in ("0", "0.27"):
            p = run("--train", train, "--held-out", "edge_on=" + held, "--min-edge-m", edge, "--out", out)
            self.assertEqual(p.returncode, 0, p.stderr)
            with open(out) as f:
                results[edge] = json.load(f)
        every, kept = results["0"]["held_out"]["edge_on"], results["0.27"]["held_out"]["edge_on"]
        self.assertEqual(results["0.27"]["min_edge_m"], 0.27)
        # The windows that start or end in the span, 4.5 s of starts 0.1-0.15 s apart (the first
        # frame 0.1 s after the last start, the frames 40-60 ms apart), leave each recording.
        for a, b in zip(every["per_recording"], kept["per_recording"]):
            self.assertGreaterEqual(a["starts"] - b["starts"], 4.5 / 0.15 - 1, a["recording"])
            self.assertLessEqual(a["starts"] - b["starts"], 4.5 / 0.1 + 1, a["recording"])
        # The swing is predicted where the camera saw the cloth, not across the collapse.
        self.assertGreater(kept["skill"], 0.6)
        self.assertLess(every["skill"], kept["skill"])

    def test_a_response_even_in_the_swing_needs_the_kernel_map(self):
        train = self.session("train", range(1, 7), rise_only=True)
        held = self.session("held", range(11, 14), rise_only=True)
        results, stdout = {}, {}
        for name, flags in (("linear", []), ("kernel", ["--kernel"])):
            out = os.path.join(self.work, name + ".json")
            p = run("--train", train, "--held-out", "rise=" + held, "--out", out, *flags)
            self.assertEqual(p.returncode, 0, p.stderr)
            stdout[name] = p.stdout
            with open(out) as f:
                results[name] = json.load(f)
        linear, kernel = results["linear"]["held_out"]["rise"], results["kernel"]["held_out"]["rise"]
        self.assertEqual(results["kernel"]["predictor"], "gaussian kernel ridge")
        self.assertEqual(results["linear"]["predictor"], "linear")
        self.assertGreater(linear["rigid_m"], 0.003, "the rise must be worth predicting")
        # The same baseline on the same starts: only the map differs.
        self.assertAlmostEqual(linear["rigid_m"], kernel["rigid_m"], places=12)
        # The linear map keeps what persists (the rise now is part of its input); the kernel map
        # also predicts how the rise changes (measured: +0.53 and +0.66).
        self.assertGreater(kernel["skill"], linear["skill"] + 0.08, stdout["kernel"])
        self.assertIn("cross-validated", stdout["kernel"])

    def test_a_rigid_cloth_leaves_nothing_to_predict(self):
        train, held = self.session("train", range(1, 4), rigid=True), self.session("held", [21], rigid=True)
        p = run("--train", train, "--held-out", "rigid=" + held)
        self.assertEqual(p.returncode, 0, p.stderr)
        self.assertIn("n/a (the rigid baseline is exact)", p.stdout)

    def test_bad_input_is_one_line_exit_2_and_writes_nothing(self):
        train = self.session("train", [1, 2])
        t, low, up = pendulum(3)
        t[40] = t[38]  # a frame that goes back in time
        bad = os.path.join(self.work, "bad", "rec")
        write_recording(bad, t, low, up)
        out = os.path.join(self.work, "never.json")
        for args, message in [(["--train", train, "--held-out", "b=" + bad], "mesh.csv:42: t_s ="),
                              (["--train", train, "--held-out", "nonsense"], "expected NAME=DIR"),
                              (["--train", train, "--held-out", "x=" + os.path.join(self.work, "none")], "no such"),
                              (["--train", train, "--held-out", "x=" + train, "--horizon-s", "0"], "expected a horizon"),
                              (["--train", train, "--held-out", "x=" + train, "--min-edge-m", "-1"], "expected a length"),
                              (["--train", train, "--held-out", "x=" + train, "--ridge", "lots"], "expected a number >= 0 or cv"),
                              (["--train", train, "--held-out", "x=" + train, "--kernel", "--groups"], "takes no --groups"),
                              (["--train", train, "--held-out", "x=" + train, "--mesh-features", "--open-loop"],
                               "takes no --open-loop")]:
            p = run(*(args + ["--out", out]))
            tool_test_support.assert_refused(self, p, out, message)


if __name__ == "__main__":
    tool_test_support.main()
