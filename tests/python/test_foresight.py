"""Tests of the Python module (python/foresight_python.cpp), run by ctest
(tests/python/CMakeLists.txt) with the module's build folder on sys.path."""
import math
import os
import unittest

import numpy as np

import foresight

HERE = os.path.dirname(os.path.abspath(__file__))
TINY = os.path.join(HERE, "..", "..", "experiments", "examples", "tiny.json")


def tiny(**extra):
    exp = {
        "name": "py-tiny", "seed": 3, "trials": 4,
        "world": {"type": "random_grid", "width": 20, "height": 20, "static_obstacles": 30,
                  "dynamic_obstacles": {"type": "axis_bounce", "count": 6, "speed_min": 0.2, "speed_max": 1.0}},
        "sensor": {"type": "gaussian_position", "noise_std": 0.3},
        "methods": [
            {"label": "A*", "estimator": "last_observation", "risk": "snapshot", "planner": "astar"},
            {"label": "UKF-A*", "estimator": {"type": "ukf", "q": 0.01},
             "risk": {"type": "arrival_time", "horizon": 5}, "planner": "astar"},
        ],
        "sweep": {"/world/dynamic_obstacles/count": [3, 6]},
    }
    exp.update(extra)
    return exp


class LastObservation:
    """The built-in last_observation estimator, written in Python."""

    def __init__(self, params):
        self.params = params

    def reset(self, setup):
        self.n = setup["count"]
        self.r2 = max(setup["measurement_std"] ** 2, 1e-12)
        self.last = np.zeros((self.n, 2))
        self.seen = np.zeros(self.n, dtype=bool)

    def step(self, tick, z):
        for i, x, y in z:
            i = int(i)
            if 0 <= i < self.n and math.isfinite(x) and math.isfinite(y):
                self.last[i] = (x, y)
                self.seen[i] = True

    def forecast(self, horizon):
        means = np.broadcast_to(self.last, (horizon + 1, self.n, 2)).copy()
        covs = np.broadcast_to(np.eye(2) * self.r2, (horizon + 1, self.n, 2, 2)).copy()
        return means, covs, self.seen.copy()


class StraightLine:
    """A planner that walks the diagonal, then straight: optimal on an empty grid."""

    def __init__(self, params):
        pass

    def solve(self, start, goal, t0, blocked):
        x, y = start
        path = [(x, y)]
        while (x, y) != tuple(goal):
            x += (goal[0] > x) - (goal[0] < x)
            y += (goal[1] > y) - (goal[1] < y)
            path.append((x, y))
        return path


class Module(unittest.TestCase):
    def test_version_and_plugins(self):
        self.assertRegex(foresight.__version__, r"^\d+\.\d+\.\d+")
        p = foresight.plugins()
        for name in ("astar", "sipp"):
            self.assertIn(name, p["planner"])
        for name in ("kf", "ukf", "last_observation"):
            self.assertIn(name, p["estimator"])


class Plan(unittest.TestCase):
    def test_four_connected_cost_is_manhattan(self):
        r = foresight.plan(np.zeros((8, 10), dtype=bool), (0, 0), (9, 7), connectivity=4)
        self.assertAlmostEqual(r["cost"], 16.0, places=9)

    def test_octile_cost_on_an_empty_grid(self):
        grid = np.zeros((8, 10), dtype=bool)
        r = foresight.plan(grid, (0, 0), (9, 7))
        self.assertEqual(r["status"], "found")
        self.assertEqual(r["path"][0], (0, 0))
        self.assertEqual(r["path"][-1], (9, 7))
        self.assertAlmostEqual(r["cost"], 7 * math.sqrt(2) + 2, places=9)

    def test_a_wall_is_walked_around_and_a_closed_one_has_no_path(self):
        grid = np.zeros((5, 5), dtype=bool)
        grid[0:4, 2] = True  # a wall at x = 2, open at y = 4
        r = foresight.plan(grid, (0, 0), (4, 0))
        self.assertEqual(r["status"], "found")
        self.assertTrue(all(not grid[y, x] for x, y in r["path"]))
        self.assertIn((2, 4), r["path"])
        grid[4, 2] = True
        self.assertEqual(foresight.plan(grid, (0, 0), (4, 0))["status"], "no_path")

    def test_astar_and_dstar_lite_agree(self):
        rng = np.random.default_rng(5)
        for _ in range(5):
            grid = rng.random((30, 30)) < 0.25
            grid[0, 0] = grid[29, 29] = False
            a = foresight.plan(grid, (0, 0), (29, 29), "astar")
            d = foresight.plan(grid, (0, 0), (29, 29), "dstar_lite")
            self.assertEqual(a["status"], d["status"])
            if a["status"] == "found":
                self.assertAlmostEqual(a["cost"], d["cost"], places=9)

    def test_bad_planner_name_is_a_value_error(self):
        with self.assertRaises(ValueError) as e:
            foresight.plan(np.zeros((3, 3), dtype=bool), (0, 0), (2, 2), "astra")
        self.assertIn("astra", str(e.exception))


class Track(unittest.TestCase):
    def test_kf_and_ukf_agree_on_a_linear_model(self):
        t = np.arange(30)
        z = np.column_stack([t, np.zeros_like(t), 2.0 + 0.5 * t, 3.0 + 0.25 * t]).astype(float)
        kf = foresight.track("kf", z, params={"motion": "cv"}, horizon=3)
        ukf = foresight.track("ukf", z, params={"motion": "cv"}, horizon=3)
        np.testing.assert_allclose(kf["mean"], ukf["mean"], atol=1e-7)
        np.testing.assert_allclose(kf["cov"], ukf["cov"], atol=1e-7)
        np.testing.assert_allclose(kf["forecast_mean"], ukf["forecast_mean"], atol=1e-7)
        # A noiseless straight line: the estimate is on it, its forecast ahead of it.
        self.assertLess(abs(kf["mean"][-1, 0] - (2.0 + 0.5 * 29)), 0.05)
        self.assertLess(abs(kf["forecast_mean"][-1, 2, 0] - (2.0 + 0.5 * 32)), 0.1)
        self.assertEqual(kf["mean"].shape, (30, 2))
        self.assertEqual(kf["forecast_cov"].shape, (30, 3, 2, 2))

    def test_bad_rows_are_value_errors(self):
        with self.assertRaises(ValueError):
            foresight.track("kf", np.zeros((3, 3)))
        with self.assertRaises(ValueError):
            foresight.track("kf", np.array([[2.0, 0, 1, 1], [1.0, 0, 1, 1]]))
        with self.assertRaises(ValueError):
            foresight.track("kf", np.zeros((2, 4)), params={"qq": 1})


class Run(unittest.TestCase):
    def test_rows_are_typed_and_complete(self):
        df = foresight.run(tiny())
        self.assertEqual(len(df), 2 * 4 * 2)  # configurations x trials x methods
        col = "/world/dynamic_obstacles/count"
        self.assertTrue(np.issubdtype(df[col].dtype, np.integer))
        self.assertEqual(sorted(df[col].unique()), [3, 6])
        self.assertEqual(set(df["method"]), {"A*", "UKF-A*"})
        self.assertEqual(set(df["estimator"]), {"last_observation", "ukf"})
        self.assertTrue((df["seed"] >= 0).all())
        self.assertTrue(df.loc[~df["success"], "path_length"].isna().all())
        self.assertTrue((df.loc[df["success"], "path_length"] > 0).all())

    def test_a_file_and_its_dict_give_the_same_rows(self):
        import json
        with open(TINY) as f:
            doc = json.load(f)
        a = foresight.run(TINY, trials=2)
        b = foresight.run(doc, trials=2)
        cols = [c for c in a.columns if "time" not in c]
        self.assertTrue(a[cols].equals(b[cols]))

    def test_jobs_do_not_change_results(self):
        a = foresight.run(tiny(), jobs=1)
        b = foresight.run(tiny(), jobs=2)
        cols = [c for c in a.columns if "time" not in c]
        self.assertTrue(a[cols].equals(b[cols]))

    def test_bad_input_names_the_pointer(self):
        with self.assertRaises(ValueError) as e:
            foresight.run(tiny(trials="many"))
        self.assertIn("/trials", str(e.exception))


class PythonPlugins(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        foresight.register_estimator("py_last_observation", LastObservation)
        foresight.register_planner("py_straight", StraightLine)

    def test_a_python_estimator_equals_the_builtin_one(self):
        exp = tiny()
        exp["methods"] = [
            {"label": "C++", "estimator": "last_observation", "risk": "snapshot", "planner": "astar"},
            {"label": "Python", "estimator": "py_last_observation", "risk": "snapshot", "planner": "astar"},
        ]
        df = foresight.run(exp, jobs=2)
        cols = ["config", "trial", "success", "failure", "ticks", "path_length", "plans", "expansions_total"]
        a = df[df["method"] == "C++"][cols].reset_index(drop=True)
        b = df[df["method"] == "Python"][cols].reset_index(drop=True)
        self.assertTrue(a.equals(b), (a, b))
        self.assertIn("py_last_observation", foresight.plugins()["estimator"])

    def test_a_python_planner_plans(self):
        r = foresight.plan(np.zeros((6, 6), dtype=bool), (0, 0), (5, 3), "py_straight")
        self.assertEqual(r["status"], "found")
        self.assertAlmostEqual(r["cost"], foresight.plan(np.zeros((6, 6), dtype=bool), (0, 0), (5, 3))["cost"])

    def test_a_python_planner_through_a_wall_is_no_path(self):
        grid = np.zeros((6, 6), dtype=bool)
        grid[:, 3] = True
        self.assertEqual(foresight.plan(grid, (0, 0), (5, 0), "py_straight")["status"], "no_path")


if __name__ == "__main__":
    unittest.main()
