#!/usr/bin/env python3
"""tools/frames_at_grasp_width on replay folders made here: a recording whose grasped edge
collapses to half the grasp's width on a known span of frames (as a cloth turned edge-on to the
camera is measured), with a model that is right where the edge is whole and wrong where it is
not. On all frames the tool reproduces replay.json's two figures; on the kept frames it keeps
exactly the whole-edge span and scores the model there; bad input is one line, exit 2, nothing
written.
"""
import json
import math
import os

import numpy as np

import tool_test_support

WIDTH = 0.30


def cloth(collapsed):
    """200 frames at irregular times; the grasp moves sideways; the edge half as wide where
    `collapsed` (a boolean per frame). Returns t, lower (L, R) and upper (L, R) corners."""
    rng = np.random.default_rng(3)
    t = np.cumsum(rng.uniform(0.015, 0.025, 200))
    t -= t[0]
    x = 0.1 * np.sin(t)
    half = np.where(collapsed, WIDTH / 4, WIDTH / 2)
    upper = np.stack([x - half, np.zeros_like(t), np.full_like(t, 0.6), x + half, np.zeros_like(t), np.full_like(t, 0.6)], 1)
    lower = upper.copy()
    lower[:, [2, 5]] -= 0.3
    lower[:, [0, 3]] += 0.02 * np.sin(3 * t)[:, None]  # a swing the rigid baseline misses
    return t, lower, upper


def write_recording(folder, t, lower, upper):
    os.makedirs(folder, exist_ok=True)
    nodes = [lower[:, 0:3], lower[:, 3:6], upper[:, 0:3], upper[:, 3:6]]
    with open(os.path.join(folder, "meta.json"), "w") as f:
        json.dump({"format": "clothmpc-recording/1", "frame": "world", "frames": len(t), "n_rows": 2, "n_cols": 2,
                   "units": "m, s"}, f)
    header = ["t_s"] + ["%s%d" % (a, k) for a in "xyz" for k in range(4)]
    rows = [[t[i]] + [nodes[k][i, a] for a in range(3) for k in range(4)] for i in range(len(t))]
    np.savetxt(os.path.join(folder, "mesh.csv"), np.array(rows), delimiter=",", header=",".join(header), comments="",
               fmt="%.12g")


def write_replay(folder, recording, t, real, model, rigid):
    """replay.csv and the replay.json fields the tool reads, the figures computed as replay does."""
    os.makedirs(folder, exist_ok=True)
    cols = ["t_s"] + ["real_%s%s_m" % (a, s) for s in "LR" for a in "xyz"] + \
        ["model_%s%s_m" % (a, s) for s in "LR" for a in "xyz"] + ["lower_corner_error_m"]
    err = np.sqrt(np.sum((model - real).reshape(-1, 2, 3) ** 2, axis=2).mean(axis=1))
    np.savetxt(os.path.join(folder, "replay.csv"), np.column_stack([t, real, model, err]), delimiter=",",
               header=",".join(cols), comments="", fmt="%.12g")
    rmse = lambda pred: math.sqrt(np.sum((pred - real).reshape(-1, 2, 3) ** 2, axis=2).mean())
    with open(os.path.join(folder, "replay.json"), "w") as f:
        json.dump({"recording": recording, "lower_corner_rmse_m": rmse(model),
                   "baseline": {"lower_corner_rmse_m": rmse(rigid)}}, f)


class FramesAtGraspWidth(tool_test_support.ToolTest):
    def run_tool(self, *args):
        return tool_test_support.run_tool(*args)

    def make(self):
        collapsed = np.zeros(200, dtype=bool)
        collapsed[120:170] = True
        t, lower, upper = cloth(collapsed)
        rec = os.path.join(self.work, "rec")
        write_recording(rec, t, lower, upper)
        # The model: exact where the edge is whole, 5 cm off where it collapsed.
        model = lower.copy()
        model[collapsed, 2] -= 0.05
        model[collapsed, 5] -= 0.05
        rigid = np.hstack([upper[:, 0:3] + (lower[0, 0:3] - upper[0, 0:3]), upper[:, 3:6] + (lower[0, 3:6] - upper[0, 3:6])])
        replay = os.path.join(self.work, "replay")
        write_replay(replay, rec, t, lower, model, rigid)
        return replay, collapsed, lower, rigid

    def test_reproduces_the_replay_and_keeps_the_whole_edge_frames(self):
        replay, collapsed, lower, rigid = self.make()
        out = os.path.join(self.work, "widths.json")
        p = self.run_tool(replay, "--out", out)
        self.assertEqual(p.returncode, 0, p.stderr)
        with open(out) as f:
            r = json.load(f)
        rec = r["recordings"][0]
        with open(os.path.join(replay, "replay.json")) as f:
            summary = json.load(f)
        self.assertAlmostEqual(rec["all"]["model_m"], summary["lower_corner_rmse_m"], places=9)
        self.assertAlmostEqual(rec["all"]["rigid_m"], summary["baseline"]["lower_corner_rmse_m"], places=9)
        self.assertEqual(rec["kept_frames"], int((~collapsed).sum()))
        self.assertLess(rec["kept"]["model_m"], 1e-9)  # the model is exact on the kept frames
        kept_rigid = math.sqrt(np.sum((rigid - lower)[~collapsed].reshape(-1, 2, 3) ** 2, axis=2).mean())
        self.assertAlmostEqual(rec["kept"]["rigid_m"], kept_rigid, places=9)
        self.assertAlmostEqual(r["pooled"]["kept"]["skill"], 1.0, places=6)
        self.assertLess(r["pooled"]["all"]["skill"], 0.9)  # the collapsed frames cost the model
        self.assertIn("kept 75 % of the frames", p.stdout)

    def test_a_threshold_below_the_collapse_keeps_every_frame(self):
        replay, _, _, _ = self.make()
        p = self.run_tool(replay, "--min-fraction", "0.4", "--out", os.path.join(self.work, "w.json"))
        self.assertEqual(p.returncode, 0, p.stderr)
        self.assertIn("kept 100 % of the frames", p.stdout)

    def test_bad_input_is_one_line_and_exit_2(self):
        replay, _, _, _ = self.make()
        out = os.path.join(self.work, "never.json")
        for args in ([os.path.join(self.work, "nothing")], [replay, "--min-fraction", "1.5"],
                     [replay, "--grasp-width-m", "0"]):
            p = self.run_tool(*(args + ["--out", out]))
            tool_test_support.assert_refused(self, p, out)
        # A replay whose recording is gone.
        with open(os.path.join(replay, "replay.json")) as f:
            j = json.load(f)
        j["recording"] = os.path.join(self.work, "gone")
        with open(os.path.join(replay, "replay.json"), "w") as f:
            json.dump(j, f)
        tool_test_support.assert_refused(self, self.run_tool(replay, "--out", out), out, "gone")


if __name__ == "__main__":
    tool_test_support.main()
