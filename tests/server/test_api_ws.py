"""WebSocket API v1 against a running safenav (simulated base and laser, bundled map)."""
import json
import unittest

from safenav_server import ServerTestCase, angle_diff, distance


class WebSocketApi(ServerTestCase):
    def setUp(self):
        self.c = self.server.connect()
        self.addCleanup(self.c.close)
        self.c.request({"op": "release"})
        self.c.request({"op": "cancel"})

    def schema(self, name):
        return next(p for p in self.c.hello["params_schema"] if p["name"] == name)

    def goal_near(self, dx, dy, yaw):
        pose = self.c.latest_state()["pose"]
        return {"x": pose["x"] + dx, "y": pose["y"] + dy, "yaw": yaw}

    def test_hello_carries_protocol_session_schema_and_map(self):
        h = self.c.hello
        self.assertEqual(h["protocol"], 1)
        self.assertTrue(h["server"].startswith("safenav"))
        self.assertTrue(h["session"])
        z = self.schema("z_safe")
        self.assertEqual(z["unit"], "m")
        for key in ("min", "max", "default", "value", "doc"):
            self.assertIn(key, z)
        self.assertLessEqual(z["min"], z["value"])
        self.assertLessEqual(z["value"], z["max"])
        m = h["map"]
        self.assertEqual(m["type"], "map")
        self.assertGreater(m["width"], 0)
        self.assertGreater(m["resolution"], 0)
        self.assertEqual(len(m["origin"]), 3)
        other = self.server.connect()
        self.addCleanup(other.close)
        self.assertNotEqual(other.hello["session"], h["session"])

    def test_state_stream_has_every_documented_field(self):
        s = self.c.latest_state(where=lambda s: "scan" in s)
        for key in ("seq", "t", "pose", "velocity", "command", "nav", "mode", "qp", "V1",
                    "min_clearance", "z_safe", "robot_radius", "obstacles", "goal", "route",
                    "mission", "estop", "devices", "loop"):
            self.assertIn(key, s)
        self.assertIn(s["mode"], ("z1", "z2"))
        scan = s["scan"]
        self.assertGreater(len(scan["ranges"]), 100)
        self.assertGreater(scan["range_max"], 1.0)
        self.assertEqual(s["devices"]["base"]["mode"], "simulated")
        self.assertAlmostEqual(s["loop"]["period_ms"], 25.0)

    def test_goal_is_reached(self):
        goal = self.goal_near(1.2, 0.6, 0.8)
        ack = self.c.request({"op": "goal", "pose": goal})
        self.assertEqual(ack["type"], "ack", ack)
        self.assertEqual(ack["op"], "goal")
        moving = self.c.latest_state(timeout=10, where=lambda s: s["velocity"]["v"] > 0.05)
        self.assertEqual(moving["nav"], "driving")
        self.assertTrue(moving["route"])
        done = self.c.latest_state(timeout=60, where=lambda s: s["nav"] in ("reached", "failed"))
        self.assertEqual(done["nav"], "reached")
        tol = self.schema("goal_position_tolerance")["value"]
        self.assertLessEqual(distance(done["pose"], goal), tol + 0.02)
        self.assertLessEqual(angle_diff(done["pose"]["yaw"], goal["yaw"]),
                             self.schema("goal_heading_tolerance")["value"] + 0.02)
        self.c.next_of("event", where=lambda e: "reached" in e["message"])

    def test_set_params_accepted_broadcast_and_refused(self):
        watcher = self.server.connect()
        self.addCleanup(watcher.close)
        ack = self.c.request({"op": "set_params", "values": {"k1": 1.3}})
        self.assertEqual(ack["type"], "ack", ack)
        self.assertEqual(ack["result"]["values"], {"k1": 1.3})
        p = watcher.next_of("params", where=lambda m: m["values"]["k1"] == 1.3)
        self.assertIn("z_safe", p["values"])
        err = self.c.request({"op": "set_params", "values": {"z_safe": -0.1, "k1": 2.0}})
        self.assertEqual(err["type"], "error")
        self.assertEqual(err["code"], "invalid_param")
        self.assertIn("z_safe = -0.1 m is invalid: must be >= 0", err["message"])
        values = self.c.request({"op": "get_params"})["result"]["values"]
        self.assertEqual(values["k1"], 1.3)  # all or nothing
        self.c.request({"op": "set_params", "values": {"k1": self.schema("k1")["default"]}})

    def test_z_safe_change_reaches_the_state_stream(self):
        old = self.schema("z_safe")["value"]
        self.assertEqual(self.c.request({"op": "set_params", "values": {"z_safe": 0.42}})["type"], "ack")
        self.c.latest_state(where=lambda s: abs(s["z_safe"] - 0.42) < 1e-9)
        self.c.request({"op": "set_params", "values": {"z_safe": old}})
        self.server.wait_roadmap()

    def test_every_bad_input_class_is_refused_without_state_change(self):
        before = self.c.request({"op": "get_params"})["result"]["values"]
        cases = [
            ("{not json", "malformed_json"),
            ("[1,2,3]", "malformed_json"),
            (json.dumps({"op": "teleport"}), "unknown_op"),
            (json.dumps({"id": 5}), "invalid_field"),
            (json.dumps({"op": "goal", "pose": {"x": "1", "y": 0, "yaw": 0}}), "invalid_field"),
            (json.dumps({"op": "goal", "pose": {"x": 1, "y": 0}}), "invalid_field"),
            ('{"op":"goal","pose":{"x":1e999,"y":0,"yaw":0}}', "malformed_json"),
            (json.dumps({"op": "goal", "pose": {"x": 9e4, "y": 0, "yaw": 0}}), "invalid_field"),
            (json.dumps({"op": "subscribe", "rate_hz": 500}), "invalid_field"),
            (json.dumps({"op": "set_params", "values": {"nope": 1}}), "invalid_param"),
            (json.dumps({"op": "set_params", "values": {"z_safe": "big"}}), "invalid_param"),
            (json.dumps({"op": "estop", "reason": "x" * 70000}), "too_large"),
        ]
        for text, code in cases:
            with self.subTest(text=text[:60]):
                self.c.send(text)
                err = self.c.next_of("error")
                self.assertEqual(err["code"], code, err)
                self.assertTrue(err["message"])
        self.c.ws.send_binary(b"\x00\x01binary")
        self.assertEqual(self.c.next_of("error")["code"], "malformed_json")
        s = self.c.latest_state()
        self.assertFalse(s["estop"]["engaged"])
        self.assertIsNone(s["goal"])
        self.assertEqual(self.c.request({"op": "get_params"})["result"]["values"], before)

    def test_goal_outside_the_map_is_refused(self):
        m = self.c.hello["map"]
        x = m["origin"][0] + m["width"] * m["resolution"] + 5.0
        err = self.c.request({"op": "goal", "pose": {"x": x, "y": 0, "yaw": 0}})
        self.assertEqual(err["type"], "error")
        self.assertEqual(err["code"], "invalid_field")
        self.assertIn("outside the map", err["message"])

    def test_estop_stops_the_robot_and_only_release_clears_it(self):
        goal = self.goal_near(-2.0, -1.0, 0.0)
        self.assertEqual(self.c.request({"op": "goal", "pose": goal})["type"], "ack")
        self.c.latest_state(timeout=15, where=lambda s: s["velocity"]["v"] > 0.1)
        ack = self.c.request({"op": "estop", "reason": "test"})
        self.assertEqual(ack["type"], "ack")
        first = self.c.latest_state(where=lambda s: s["estop"]["engaged"])
        self.assertEqual(first["nav"], "estop")
        self.assertEqual(first["estop"]["reason"], "test")
        self.assertEqual(first["command"], {"v": 0.0, "omega": 0.0})
        still = self.c.latest_state(timeout=10, where=lambda s: abs(s["velocity"]["v"]) < 1e-3)
        for s in self.c.states_after(first["seq"] - 1):
            if s["seq"] <= still["seq"]:
                self.assertEqual(s["command"], {"v": 0.0, "omega": 0.0})
                self.assertEqual(s["nav"], "estop")
        err = self.c.request({"op": "goal", "pose": goal})
        self.assertEqual(err["type"], "error")
        self.assertEqual(err["code"], "not_allowed")
        self.assertEqual(self.c.request({"op": "release"})["type"], "ack")
        self.c.latest_state(where=lambda s: s["nav"] == "idle" and not s["estop"]["engaged"])

    def test_pause_resume_cancel(self):
        goal = self.goal_near(-1.5, 1.5, 1.0)
        self.c.request({"op": "goal", "pose": goal})
        self.c.latest_state(timeout=15, where=lambda s: s["nav"] == "driving")
        self.assertEqual(self.c.request({"op": "pause"})["type"], "ack")
        paused = self.c.latest_state(where=lambda s: s["nav"] == "paused")
        self.assertEqual(paused["command"], {"v": 0.0, "omega": 0.0})
        self.assertEqual(self.c.request({"op": "resume"})["type"], "ack")
        self.c.latest_state(where=lambda s: s["nav"] == "driving")
        self.assertEqual(self.c.request({"op": "cancel"})["type"], "ack")
        idle = self.c.latest_state(where=lambda s: s["nav"] == "idle")
        self.assertIsNone(idle["goal"])
        self.assertEqual(idle["command"], {"v": 0.0, "omega": 0.0})

    def test_mission_over_two_goals(self):
        a = self.goal_near(1.0, 0.0, 0.0)
        b = dict(a, x=a["x"] + 0.0, y=a["y"] + 1.0, yaw=1.5)
        ack = self.c.request({"op": "mission", "goals": [a, b]})
        self.assertEqual(ack["result"]["count"], 2)
        self.c.latest_state(timeout=60, where=lambda s: s["mission"]["index"] == 1)
        done = self.c.latest_state(timeout=60, where=lambda s: s["nav"] in ("reached", "failed"))
        self.assertEqual(done["nav"], "reached")
        self.assertLessEqual(distance(done["pose"], b), 0.1)

    def test_load_map_errors_and_success(self):
        for path, text in (("no/such/map.yaml", "no map file"),
                           ("../../../../etc/passwd.yaml", "outside"),
                           ("default/depot.pgm", ".yaml")):
            with self.subTest(path=path):
                err = self.c.request({"op": "load_map", "path": path})
                self.assertEqual(err["type"], "error")
                self.assertIn(text, err["message"])
        version = self.c.hello["map"]["version"]
        ack = self.c.request({"op": "load_map", "path": "default/depot.yaml"})
        self.assertEqual(ack["type"], "ack", ack)
        m = self.c.next_of("map", timeout=120)
        self.assertGreater(m["version"], version)
        self.server.wait_roadmap()

    def test_subscribe_is_acknowledged(self):
        ack = self.c.request({"op": "subscribe", "rate_hz": 5})
        self.assertEqual(ack["result"]["rate_hz"], 5)
        self.c.latest_state()

    def test_connections_without_subprotocol_or_on_other_paths_are_refused(self):
        with self.assertRaises(Exception):
            c = self.server.connect(subprotocol=None)
            c.close()
        with self.assertRaises(Exception):
            c = self.server.connect(path="/elsewhere")
            c.close()


if __name__ == "__main__":
    unittest.main()
