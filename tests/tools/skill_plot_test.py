#!/usr/bin/env python3
"""tools/plot/skill_plot.py on a report it is given: the figure is written (a PNG, atomically,
nothing left beside it) with the maps' results drawn where their score says, a diverged model
does not stop it, and bad input is one line, exit 2, nothing written."""
import csv
import json
import os

import tool_test_support

COLUMNS = ["model", "session", "recordings", "horizon_model_m", "horizon_rigid_m", "horizon_cv_m", "horizon_skill",
           "horizon_skill_cv", "horizon_turning_m", "horizon_skill_turning", "horizon_beats_turning", "open_loop_turning_m",
           "open_loop_skill_turning", "open_loop_beats_turning", "horizon_beats", "open_loop_model_m", "open_loop_rigid_m",
           "open_loop_skill", "open_loop_beats"]


def row(model, session, horizon_skill, open_loop_skill):
    rigid, turning = 0.04, 0.037
    m, o = rigid * (1 - horizon_skill), rigid * (1 - open_loop_skill)
    return {"model": model, "session": session, "recordings": 3, "horizon_model_m": m, "horizon_rigid_m": rigid,
            "horizon_cv_m": 0.1, "horizon_skill": horizon_skill, "horizon_skill_cv": 1 - m / 0.1,
            "horizon_turning_m": turning, "horizon_skill_turning": 1 - m / turning, "horizon_beats_turning": 1,
            "open_loop_turning_m": turning, "open_loop_skill_turning": 1 - o / turning, "open_loop_beats_turning": 1,
            "horizon_beats": 2, "open_loop_model_m": o, "open_loop_rigid_m": rigid, "open_loop_skill": open_loop_skill,
            "open_loop_beats": 2}


run = tool_test_support.run_tool


class SkillPlot(tool_test_support.ToolTest):
    def report(self, rows, columns=COLUMNS):
        with open(os.path.join(self.work, "report.csv"), "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=columns, extrasaction="ignore")
            w.writeheader()
            w.writerows(rows)

    def ceiling(self, name, score, skills):
        path = os.path.join(self.work, name)
        with open(path, "w") as f:
            json.dump({"score": score, "held_out": {s: {"skill": v} for s, v in skills.items()}}, f)
        return path

    def test_the_figure_is_written_with_every_model_and_map(self):
        self.report([row("com", "valid", -0.05, 0.10), row("fem", "valid", 0.10, 0.17),
                     row("com", "closed", -0.08, -0.17), row("diverged", "closed", float("nan"), -3.0)])
        self.ceiling("ceiling_horizon.json", "horizon", {"valid": 0.35, "closed": 0.27})
        kernel = self.ceiling("kernel.json", "open loop", {"valid": 0.25, "closed": 0.25})
        p = run(self.work, "--ceiling", "kernel map=" + kernel)
        self.assertEqual(p.returncode, 0, p.stderr)
        png = os.path.join(self.work, "skill.png")
        with open(png, "rb") as f:
            self.assertEqual(f.read(8), b"\x89PNG\r\n\x1a\n")
        self.assertGreater(os.path.getsize(png), 20000, "four panels of bars and lines")
        self.assertEqual([e for e in os.listdir(self.work) if e.endswith(".tmp")], [], "no temporary file left")
        self.assertIn("wrote " + png, p.stdout)

    def test_bad_input_is_one_line_exit_2_and_writes_nothing(self):
        out = os.path.join(self.work, "skill.png")
        p = run(self.work)
        tool_test_support.assert_refused(self, p, out, "report.csv")
        self.report([row("com", "valid", 0.1, 0.1)], columns=[c for c in COLUMNS if c != "horizon_skill_turning"])
        tool_test_support.assert_refused(self, run(self.work), out, "no column 'horizon_skill_turning'")
        self.report([row("com", "valid", 0.1, 0.1)])
        tool_test_support.assert_refused(self, run(self.work, "--ceiling", "nolabel"), out, "expected LABEL=FILE")
        bad = self.ceiling("bad.json", "tomorrow", {"valid": 0.1})
        tool_test_support.assert_refused(self, run(self.work, "--ceiling", "x=" + bad), out, "expected horizon or open loop")
        with open(os.path.join(self.work, "report.csv"), "a") as f:
            f.write("com,closed,3,abc\n")
        tool_test_support.assert_refused(self, run(self.work), out, "report.csv:3")


if __name__ == "__main__":
    tool_test_support.main()
