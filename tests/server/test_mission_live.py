"""`safenav-mission --server` against a real `safenav` in simulation (docs/api.md § Headless
missions): a mission completes with a correct report; a killed server, an emergency stop and a
refused goal each end the run with a clear message and a non-zero exit status.

The report is checked against independent evidence: the server's own state over HTTP (final
pose, parameters), and geometry (a path is at least as long as the straight line it joins).
"""
import json
import math
import os
import signal
import subprocess
import tempfile
import time
import unittest

from safenav_server import Server, ServerTestCase, angle_diff, distance, write_token_file

HERE = os.path.dirname(os.path.abspath(__file__))


def mission_bin():
    binary = os.environ.get("SAFENAV_MISSION_BIN")
    if not binary:
        raise RuntimeError("SAFENAV_MISSION_BIN is not set (ctest sets it)")
    return binary


class LiveMission(unittest.TestCase):
    def setUp(self):
        self.server = Server()
        self.addCleanup(self.server.stop)
        self.server.wait_roadmap()
        self.tmp = tempfile.TemporaryDirectory()
        self.addCleanup(self.tmp.cleanup)

    def state(self):
        status, _, s = self.server.http("GET", "/api/v1/state")
        self.assertEqual(status, 200)
        return s

    def write_mission(self, text):
        path = os.path.join(self.tmp.name, "mission.yaml")
        with open(path, "w") as f:
            f.write(text)
        return path

    def start_client(self, mission, *extra):
        report = os.path.join(self.tmp.name, "report.json")
        proc = subprocess.Popen(
            [mission_bin(), "--server", self.server.base, "--report", report, mission, *extra],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        return proc, report

    def finish(self, proc, report, timeout=120):
        try:
            out, err = proc.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
            out, err = proc.communicate()
            self.fail("safenav-mission did not finish within %d s: %s" % (timeout, err))
        with open(report) as f:
            return proc.returncode, json.load(f), err

    def wait_driving(self, timeout=30):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            s = self.state()
            if s["nav"] == "driving" and math.hypot(s["velocity"]["v"], 0) > 0.05:
                return s
            time.sleep(0.05)
        self.fail("the robot never started driving")

    def test_three_goal_mission_with_wait_and_params_completes(self):
        # The bundled map's most open point is where the server starts the robot.
        start = self.state()["pose"]
        goals = [(start["x"] + 1.5, start["y"], 1.0), (start["x"] + 1.5, start["y"] + 1.2, 3.0),
                 (start["x"], start["y"], 0.0)]
        mission = self.write_mission(
            "timeout: 200\nsteps:\n"
            "  - goal: {x: %r, y: %r, yaw: %r}\n    timeout: 60\n"
            "  - wait: 0.5\n"
            "  - params: {z_safe: 0.35}\n"
            "  - goal: {x: %r, y: %r, yaw: %r}\n    timeout: 60\n"
            "  - goal: {x: %r, y: %r, yaw: %r}\n    timeout: 60\n" % sum(goals, ()))
        t0 = time.monotonic()
        proc, report = self.start_client(mission)
        code, r, err = self.finish(proc, report, timeout=200)
        elapsed = time.monotonic() - t0
        self.assertEqual(code, 0, err)
        self.assertTrue(r["ok"], r)
        self.assertEqual(r["end"], "completed")
        self.assertEqual(r["mode"], "live")
        self.assertEqual(len(r["goals"]), 3)
        previous = start
        for g, (x, y, yaw) in zip(r["goals"], goals):
            with self.subTest(goal=g["goal"]):
                self.assertEqual(g["result"], "reached")
                self.assertTrue(g["reached"])
                self.assertAlmostEqual(g["goal"]["x"], x, places=9)
                self.assertAlmostEqual(g["goal"]["y"], y, places=9)
                self.assertEqual(g["violations"], 0)
                self.assertGreater(g["time_s"], 0)
                # A path joining two points is never shorter than the straight line (less the
                # goal tolerance at both ends).
                straight = math.hypot(x - previous["x"], y - previous["y"])
                self.assertGreater(g["path_length_m"], straight - 0.3)
                self.assertLess(g["path_length_m"], 4 * straight + 1.0)
                if g["min_clearance_m"] is not None:
                    self.assertGreaterEqual(g["min_clearance_m"], 0.3 - 1e-3)
                self.assertIsNone(g["min_map_clearance_m"])  # offline only
                previous = {"x": x, "y": y}
        # Per-goal times are wall clock on the client: they fit in the run.
        self.assertLessEqual(sum(g["time_s"] for g in r["goals"]), elapsed)
        self.assertGreaterEqual(r["wall_time_s"], sum(g["time_s"] for g in r["goals"]))
        # The server agrees: robot at the last goal, stopped, the params step applied.
        s = self.state()
        self.assertLessEqual(distance(s["pose"], {"x": goals[-1][0], "y": goals[-1][1]}), 0.15)
        self.assertLess(angle_diff(s["pose"]["yaw"], goals[-1][2]), 0.3)
        self.assertEqual(s["nav"], "reached")
        _, _, params = self.server.http("GET", "/api/v1/params")
        self.assertAlmostEqual(params["z_safe"], 0.35)

    def long_goal_mission(self):
        start = self.state()["pose"]
        return self.write_mission(
            "steps:\n  - goal: {x: %r, y: %r, yaw: 0}\n    timeout: 120\n"
            "  - goal: {x: %r, y: %r, yaw: 0}\n" %
            (start["x"] + 2.0, start["y"], start["x"], start["y"]))

    def test_server_killed_mid_mission_exits_3_with_connection_lost(self):
        proc, report = self.start_client(self.long_goal_mission())
        self.wait_driving()
        self.server.proc.send_signal(signal.SIGKILL)
        code, r, err = self.finish(proc, report, timeout=30)
        self.assertEqual(code, 3, err)
        self.assertFalse(r["ok"])
        self.assertEqual(r["end"], "connection_lost")
        self.assertIn("connection to the server lost", r["message"])
        self.assertIn("connection to the server lost", err)
        self.assertEqual(r["goals"][0]["result"], "failed")
        self.assertFalse(r["goals"][0]["reached"])

    def test_emergency_stop_during_the_mission_exits_1(self):
        proc, report = self.start_client(self.long_goal_mission())
        self.wait_driving()
        status, _, _ = self.server.http("POST", "/api/v1/estop", {"reason": "person in the aisle"})
        self.assertEqual(status, 200)
        code, r, err = self.finish(proc, report, timeout=30)
        self.assertEqual(code, 1, err)
        self.assertEqual(r["end"], "emergency_stop")
        self.assertIn("person in the aisle", r["message"])
        self.assertEqual(r["goals"][0]["result"], "failed")
        self.assertEqual(len(r["goals"]), 1)  # the second goal was never sent
        self.assertEqual(self.state()["nav"], "estop")

    def test_refused_goal_exits_1_with_the_servers_reason(self):
        mission = self.write_mission("goals: [{x: 9000, y: 9000, yaw: 0}]\n")
        proc, report = self.start_client(mission)
        code, r, err = self.finish(proc, report, timeout=30)
        self.assertEqual(code, 1, err)
        self.assertEqual(r["end"], "refused")
        self.assertIn("invalid_field", r["message"])
        self.assertIn("outside the map", r["message"])

    def test_no_server_listening_exits_3(self):
        mission = self.write_mission("goals: [{x: 0, y: 0, yaw: 0}]\n")
        port = self.server.port
        self.server.stop()
        report = os.path.join(self.tmp.name, "report.json")
        proc = subprocess.run(
            [mission_bin(), "--server", "ws://127.0.0.1:%d" % port, "--report", report, mission],
            capture_output=True, text=True, timeout=60)
        self.assertEqual(proc.returncode, 3, proc.stderr)
        self.assertIn("cannot connect to ws://127.0.0.1:%d/ws" % port, proc.stderr)


class LiveMissionWithTokens(ServerTestCase):
    """A server started with --tokens (docs/security.md): the client authenticates first."""

    wait_for_roadmap = False

    @classmethod
    def server_arguments(cls, folder):
        path, cls.tokens = write_token_file(
            folder, {"alice": ["operator", "tuner"], "wall": ["viewer"]})
        return ("--tokens", path)

    def state(self):
        """The newest state over HTTP (with alice's token), once the server has one."""
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            status, _, s = self.server.http(
                "GET", "/api/v1/state", headers={"Authorization": "Bearer " + self.tokens["alice"]})
            if status == 200:
                return s
            time.sleep(0.1)
        self.fail("no state from the server within 60 s (last status %d)" % status)

    def run_mission(self, env_token=None, *args):
        s = self.state()
        mission = os.path.join(self.dir.name, "m.yaml")
        with open(mission, "w") as f:
            f.write("goals: [{x: %r, y: %r, yaw: 0}]\n" % (s["pose"]["x"] + 0.8, s["pose"]["y"]))
        report = os.path.join(self.dir.name, "r.json")
        env = dict(os.environ)
        env.pop("SAFENAV_TOKEN", None)
        if env_token:
            env["SAFENAV_TOKEN"] = env_token
        p = subprocess.run([mission_bin(), "--server", self.server.base, "--report", report,
                            mission, *args], capture_output=True, text=True, timeout=120,
                           env=env)
        with open(report) as f:
            return p.returncode, json.load(f), p.stderr

    def test_without_a_token_the_mission_is_refused(self):
        code, r, err = self.run_mission()
        self.assertEqual(code, 1, err)
        self.assertEqual(r["end"], "refused")
        self.assertIn("requires authentication", r["message"])

    def test_a_viewer_token_may_not_drive(self):
        code, r, err = self.run_mission(None, "--token", self.tokens["wall"])
        self.assertEqual(code, 1, err)
        self.assertEqual(r["end"], "refused")
        self.assertIn("not_allowed", r["message"])

    def test_an_operator_token_from_the_environment_completes_the_mission(self):
        code, r, err = self.run_mission(self.tokens["alice"])
        self.assertEqual(code, 0, err)
        self.assertTrue(r["ok"])
        self.assertEqual(r["goals"][0]["result"], "reached")
        self.assertNotIn(self.tokens["alice"], json.dumps(r))


if __name__ == "__main__":
    unittest.main()
