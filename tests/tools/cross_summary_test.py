#!/usr/bin/env python3
"""tools/diagnose/cross_summary.py on bench_diagnose output it is given: the goal's measures per
direction and over all of them (clean cases, observable and exact single effects, the gap closed,
the magnitudes within the tolerance and which are not), from the JSON file and from the console
text of a run stopped early; bad input is one line, exit 2."""
import json
import os

import tool_test_support

run = tool_test_support.run_tool


def bench(direction, case, seed, exact=1, observable=1, within_tol=1, rel_error=0.05, gap=1.0, named=1):
    label = ("effect/" + case if named else "none") + " | hidden []"
    return {"name": f"cross/{direction}/{case}/seed:{seed}/iterations:1/real_time", "real_time": 20.0, "label": label,
            "exact": exact, "observable": observable, "within_tol": within_tol, "rel_error": rel_error,
            "gap_closed": gap, "before_mm": 20.0, "after_mm": 15.0, "oracle_mm": 15.0, "named": named,
            "in_range": 1, "range_low": 0.5, "range_high": 1.5, "truth_factor": 1.0}


RUNS = [bench("a_to_b", "clean", 1, rel_error=float("nan"), gap=float("nan"), named=0),
        bench("a_to_b", "wind", 1),
        bench("a_to_b", "hem_mass", 1, within_tol=0, rel_error=0.46),
        bench("c_to_b", "clean", 1, rel_error=float("nan"), gap=float("nan"), named=0),
        bench("c_to_b", "bending", 1, exact=0, observable=0, within_tol=0, rel_error=float("nan"), gap=0.0, named=0),
        bench("c_to_d", "sag_offset", 2, gap=0.8)]


class CrossSummary(tool_test_support.ToolTest):
    def write(self, name, text):
        path = os.path.join(self.work, name)
        with open(path, "w") as f:
            f.write(text)
        return path

    def test_summarises_each_direction_and_all_of_them(self):
        p = run(self.write("r.json", json.dumps({"benchmarks": RUNS})))
        self.assertEqual(p.returncode, 0, p.stderr)
        out = p.stdout
        self.assertIn("a_to_b:\n  clean: effects named on 0 of 1", out)
        self.assertIn("all 3 directions:\n  clean: effects named on 0 of 2", out)
        self.assertIn("single effects: observable 3/4 (75 %); named exactly among them 3/3 (100 %)", out)
        self.assertIn("fitted within the same-model tolerance (named exactly): 2/3 (67 %)", out)
        self.assertIn("outside the tolerance: hem_mass seed 1 (a_to_b) 46 %", out)
        # Within one direction the direction is not repeated.
        self.assertIn("outside the tolerance: hem_mass seed 1 46 %", out)
        self.assertIn("gap closed above the oracle (observable): median 100 %, min 80 %, max 100 %", out)
        self.assertIn("not observable in some seed: bending", out)
        self.assertIn("| c_to_d | sag_offset | 2 | effect/sag_offset | yes | yes | 5 % |", out)

    def test_two_directions_are_both(self):
        p = run(self.write("r.json", json.dumps({"benchmarks": RUNS[:5]})))
        self.assertEqual(p.returncode, 0, p.stderr)
        self.assertIn("both directions:", p.stdout)

    def test_reads_the_console_text_of_a_run_stopped_early(self):
        line = ("cross/a_to_b/wind/seed:1/iterations:1/real_time       23.1 s         0.003 s             1 after_mm=15 "
                "before_mm=20 exact=1 gap_closed=1 in_range=1 named=1 observable=1 oracle_mm=15 range_high=1.5 range_low=0.5 "
                "rel_error=0.05 truth_factor=1 within_tol=1 effect/wind | hidden []\n")
        p = run(self.write("r.txt", "Running build/bin/bench_diagnose\n" + line))
        self.assertEqual(p.returncode, 0, p.stderr)
        self.assertIn("a_to_b:\n  clean: effects named on 0 of 0", p.stdout)
        self.assertIn("fitted within the same-model tolerance (named exactly): 1/1 (100 %)", p.stdout)

    def test_bad_input_is_one_line_and_exit_2(self):
        p = run(self.write("r.json", "{ not json"))
        self.assertEqual(p.returncode, 2)
        self.assertEqual(len(p.stderr.strip().splitlines()), 1, p.stderr)
        self.assertIn("not a Google Benchmark JSON file", p.stderr)
        p = run(os.path.join(self.work, "missing.json"))
        self.assertEqual(p.returncode, 2)
        self.assertIn("cannot be read", p.stderr)


if __name__ == "__main__":
    tool_test_support.main()
