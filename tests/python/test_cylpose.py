"""The Python module through its public calls (python/module.cpp), against the C++ results."""
import json
import math
import os
import subprocess
import tempfile
import unittest

import numpy as np

import cylpose

SOURCE = os.environ.get("CYLPOSE_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
SMOKE = os.path.join(SOURCE, "scenarios", "smoke.yaml")


class RenderTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.scenario = cylpose.load_scenario(SMOKE)
        cls.frame = cls.scenario.render(0)

    def test_views_are_arrays_of_the_documented_types_and_shapes(self):
        views = self.frame["views"]
        self.assertEqual([v["name"] for v in views], self.scenario.cameras)
        for v in views:
            h, w = v["intrinsics"]["height_px"], v["intrinsics"]["width_px"]
            self.assertEqual((v["points"].dtype, v["points"].shape), (np.float32, (h, w, 3)))
            self.assertEqual((v["rgb"].dtype, v["rgb"].shape), (np.uint8, (h, w, 3)))
            self.assertEqual((v["depth_mm"].dtype, v["depth_mm"].shape), (np.uint16, (h, w)))
            self.assertEqual((v["labels"].dtype, v["labels"].shape), (np.uint8, (h, w)))
            self.assertEqual(v["X_BC"].shape, (4, 4))
            # Views of the frame's buffers, not copies, and read-only.
            self.assertFalse(v["points"].flags.owndata)
            self.assertFalse(v["points"].flags.writeable)

    def test_points_depth_and_labels_agree_pixel_by_pixel(self):
        v = self.frame["views"][0]
        z, d = v["points"][..., 2], v["depth_mm"]
        valid = np.isfinite(z)
        self.assertGreater(valid.sum(), 1000)
        # depth is z in mm, quantised to 1 mm: within half a millimetre of the point's z.
        self.assertLessEqual(np.abs(z[valid] * 1000 - d[valid]).max(), 0.5 + 1e-3)
        self.assertTrue(np.all(d[~valid] == 0))
        # Every paper link the truth says is visible in this view has labelled pixels.
        for link, t in self.frame["truth"]["views"][0].items():
            if t["visible_pixels"] > 0:
                self.assertEqual(int((v["labels"] == link).sum()), t["visible_pixels"], link)

    def test_a_frame_outside_the_scenario_is_bad_input(self):
        with self.assertRaises(cylpose.InputError) as e:
            self.scenario.render(self.scenario.num_frames)
        self.assertIn("render: frame:", str(e.exception))


class EstimateTest(unittest.TestCase):
    def test_proposed_on_a_rendered_frame_is_close_to_the_truth(self):
        scenario = cylpose.load_scenario(SMOKE)
        frame = scenario.render(1)
        e = cylpose.estimate(frame, "proposed")
        self.assertEqual(e["status"], ["measured"] * 3)
        # smoke.yaml's gates hold proposed to 1 deg MAE on q1 and about 0.3 on q2, q3: a
        # single frame within 2 deg.
        err = np.abs(e["q_deg"] - frame["truth"]["q_deg"][:3])
        self.assertLess(err.max(), 2.0, (e, frame["truth"]["q_deg"]))

    def test_arrays_of_the_wrong_dtype_or_shape_name_the_field(self):
        frame = cylpose.load_scenario(SMOKE).render(0)
        v = dict(frame["views"][0])
        cases = [
            ("points", v["points"].astype(np.float64), "views[0].points: expected float32 of shape (H, W, 3), got float64"),
            ("points", v["points"][..., :2], "views[0].points: expected float32 of shape (H, W, 3), got float32 (424, 512, 2)"),
            ("rgb", v["rgb"][:10], "views[0].rgb: shape (10, 512, 3) is not the points'"),
            ("X_BC", np.eye(3), "views[0].X_BC: expected float64 of shape (4, 4)"),
            ("X_BC", 2 * np.eye(4), "views[0].X_BC: not a rigid transform"),
        ]
        for key, value, message in cases:
            bad = dict(v)
            bad[key] = value
            with self.assertRaises(cylpose.InputError) as e:
                cylpose.estimate({"views": [bad]})
            self.assertEqual(str(e.exception).count("\n"), 0)
            self.assertIn("observation: " + message, str(e.exception))


class ScoreTest(unittest.TestCase):
    def test_statistics_are_those_of_summary_json(self):
        truth = np.array([[10.0, -90.0, 5.0], [20.0, -80.0, 0.0], [30.0, -70.0, -5.0]])
        est = truth + np.array([[1.0, 0.0, 0.0], [-1.0, 0.0, np.nan], [3.0, 0.0, 0.0]])
        s = cylpose.score(truth, est)
        # Error = truth - estimate: -1, 1, -3 on q1.
        self.assertAlmostEqual(s["joints"]["q1"]["mean_deg"], -1.0, places=12)
        self.assertAlmostEqual(s["joints"]["q1"]["mae_deg"], 5.0 / 3, places=12)
        self.assertAlmostEqual(s["joints"]["q1"]["std_deg"], 2.0, places=12)
        self.assertEqual(s["joints"]["q3"]["unmeasurable"], 1)
        self.assertEqual(s["all"]["measured"], 8)

    def test_a_statistic_over_nothing_is_none(self):
        s = cylpose.score(np.zeros((2, 3)), np.full((2, 3), np.nan))
        self.assertIsNone(s["all"]["mae_deg"])
        self.assertEqual(s["all"]["unmeasurable"], 6)


class EvaluateTest(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.mkdtemp()

    def test_a_python_estimator_is_scored_as_the_cli_scores_a_method(self):
        calls = []

        def mine(observation):
            calls.append(observation["frame"])
            e = cylpose.estimate(observation, "proposed")
            return [None if s == "unmeasurable" else q for q, s in zip(e["q_deg"], e["status"])]

        out = os.path.join(self.dir, "out")
        summary = cylpose.evaluate(SMOKE, out=out, estimator=mine, name="mine", frames=3,
                                   methods=["proposed"])
        self.assertEqual(sorted(calls), [0, 1, 2])
        for name in ("summary.json", "errors.csv", "report.md"):
            self.assertTrue(os.path.exists(os.path.join(out, name)), name)
        with open(os.path.join(out, "summary.json")) as f:
            self.assertEqual(json.load(f), summary)
        # The same estimate through Python's arrays as through the harness: the cloud arrives
        # bit for bit (points are a view of it; rgb a copy), so the MAE is the same to 1e-9 deg
        # (both rounded to errors.csv's 1e-6 deg before scoring).
        a, b = summary["methods"]["mine"]["all"], summary["methods"]["proposed"]["all"]
        self.assertAlmostEqual(a["mae_deg"], b["mae_deg"], places=9)
        self.assertEqual(a["measured"], b["measured"] + b["compensated"])

    def test_estimator_defects_are_one_line_errors_naming_the_frame(self):
        def raises(o):
            if o["frame"] == 1:
                raise ZeroDivisionError("division by zero")
            return [0, 0, 0]

        cases = [
            (raises, "estimator 'mine': frame 1: raised ZeroDivisionError: division by zero"),
            (lambda o: "10, 20, 30", "estimator 'mine': frame 0: returned a str: expected 3 angles"),
            (lambda o: ["a", 1, 2], "estimator 'mine': frame 0: q1 is a str: expected 3 angles"),
            (lambda o: [1, 2], "estimator 'mine': frame 0: returned 2 values: expected 3 angles"),
            (lambda o: [1, 2, math.inf], "estimator 'mine': frame 0: q3 is infinite"),
        ]
        for fn, message in cases:
            out = os.path.join(self.dir, "bad")
            with self.assertRaises(cylpose.InputError) as e:
                cylpose.evaluate(SMOKE, out=out, estimator=fn, name="mine", frames=2)
            self.assertIn(message, str(e.exception))
            self.assertEqual(str(e.exception).count("\n"), 0, str(e.exception))
            self.assertFalse(os.path.exists(os.path.join(out, "summary.json")))

    def test_bad_gates_are_named_before_any_frame_runs(self):
        calls = []

        def counted(o):
            calls.append(o["frame"])
            return [0, 0, 0]

        good = {"name": "g", "metric": "q1.mae_deg", "op": "<=", "threshold": 1}
        cases = [
            ([{k: v for k, v in good.items() if k != "op"}], "evaluate: gates[0].op: missing"),
            ([good, dict(good, metric="q1.mae")], "evaluate: gates[1].metric: 'q1.mae' is not"),
            ([dict(good, op="=")], "evaluate: gates[0].op: '=' is not <=, <, >= or >"),
            ([dict(good, threshold="1")], "evaluate: gates[0].threshold: expected a number"),
            ([dict(good, metric="speedup")], "evaluate: gates[0].speedup_vs: "),
            (["q1.mae_deg <= 1"], "evaluate: gates[0]: expected a dict, got str"),
        ]
        for gates, message in cases:
            with self.assertRaises(cylpose.InputError) as e:
                cylpose.evaluate(SMOKE, out=os.path.join(self.dir, "g"), estimator=counted,
                                 name="mine", frames=2, gates=gates)
            self.assertTrue(str(e.exception).startswith(message), str(e.exception))
        self.assertEqual(calls, [])  # refused before the estimator saw a frame

    def test_none_and_nan_are_unmeasurable(self):
        summary = cylpose.evaluate(SMOKE, out=os.path.join(self.dir, "n"), name="blind", frames=2,
                                   estimator=lambda o: None if o["frame"] else [math.nan, 1, None])
        s = summary["methods"]["blind"]["all"]
        self.assertEqual((s["unmeasurable"], s["measured"]), (5, 1))

    def test_a_missing_scenario_gives_the_command_lines_message(self):
        with self.assertRaises(cylpose.InputError) as e:
            cylpose.load_scenario("/no/such/scenario.yaml")
        self.assertTrue(str(e.exception).startswith("/no/such/scenario.yaml: "), str(e.exception))
        with self.assertRaises(cylpose.InputError) as e2:
            cylpose.evaluate("/no/such/scenario.yaml", out=self.dir, estimator=lambda o: None)
        self.assertEqual(str(e.exception), str(e2.exception))
        # The very line `cylpose evaluate` prints before it exits with 2.
        cli = subprocess.run([os.environ["CYLPOSE_BINARY"], "evaluate", "/no/such/scenario.yaml",
                              "--out", self.dir], capture_output=True, text=True)
        self.assertEqual(cli.returncode, 2)
        self.assertEqual(cli.stderr, str(e.exception) + "\n")

    def test_version_names_the_commit(self):
        self.assertRegex(cylpose.__version__, r"^\d+\.\d+\.\d+$")
        self.assertRegex(cylpose.__commit__, r"^([0-9a-f]{12}(\+dirty)?|unknown)$")


if __name__ == "__main__":
    unittest.main()
