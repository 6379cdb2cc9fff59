"""HTTP API v1 against a running safenav (simulated base and laser, bundled map)."""
import struct
import time
import unittest

from safenav_server import ServerTestCase, distance


class HttpApi(ServerTestCase):
    def get(self, path):
        return self.server.http("GET", path)

    def post(self, path, body=None, raw=None):
        return self.server.http("POST", path, body=body, raw=raw)

    def test_health(self):
        status, headers, h = self.get("/api/v1/health")
        self.assertEqual(status, 200)
        self.assertIn(h["status"], ("ok", "degraded"))
        self.assertGreaterEqual(h["uptime_s"], 0)
        self.assertEqual(set(h["devices"]), {"base", "laser"})
        self.assertEqual(h["devices"]["base"]["mode"], "simulated")
        self.assertIsNone(h["devices"]["base"]["battery_voltage"])  # the simulator has none
        self.assertEqual(headers.get("Cache-Control"), "no-store")

    def test_state_params_and_map_metadata(self):
        status, _, s = self.get("/api/v1/state")
        self.assertEqual(status, 200)
        self.assertEqual(s["type"], "state")
        self.assertIn("pose", s)
        status, _, p = self.get("/api/v1/params")
        self.assertEqual(status, 200)
        self.assertIn("z_safe", p)
        status, _, m = self.get("/api/v1/map")
        self.assertEqual(status, 200)
        self.assertEqual(m["type"], "map")
        self.assertTrue(m["image"].startswith("/api/v1/map.png"))

    def test_map_png_matches_the_metadata(self):
        _, _, m = self.get("/api/v1/map")
        status, headers, png = self.get(m["image"])
        self.assertEqual(status, 200)
        self.assertEqual(headers.get("Content-Type"), "image/png")
        # PNG signature, then the IHDR chunk: width and height, big-endian (RFC 2083).
        self.assertEqual(png[:8], b"\x89PNG\r\n\x1a\n")
        self.assertEqual(png[12:16], b"IHDR")
        width, height = struct.unpack(">II", png[16:24])
        self.assertEqual((width, height), (m["width"], m["height"]))

    def test_goal_cancel_estop_release(self):
        _, _, s = self.get("/api/v1/state")
        goal = {"x": s["pose"]["x"] + 1.0, "y": s["pose"]["y"], "yaw": 0.0}
        status, _, ack = self.post("/api/v1/goal", goal)
        self.assertEqual(status, 200, ack)
        self.assertEqual(ack["goal"]["x"], goal["x"])
        deadline = time.monotonic() + 15
        while time.monotonic() < deadline:
            _, _, s = self.get("/api/v1/state")
            if s["goal"] is not None:
                break
            time.sleep(0.05)
        self.assertIsNotNone(s["goal"])
        self.assertLess(distance(s["goal"], goal), 1e-9)
        self.assertEqual(self.post("/api/v1/cancel")[0], 200)
        self.assertEqual(self.post("/api/v1/estop", {"reason": "http test"})[0], 200)
        deadline = time.monotonic() + 5
        while time.monotonic() < deadline:
            _, _, s = self.get("/api/v1/state")
            if s["estop"]["engaged"]:
                break
            time.sleep(0.05)
        self.assertEqual(s["estop"]["reason"], "http test")
        status, _, err = self.post("/api/v1/goal", goal)
        self.assertEqual(status, 403)
        self.assertEqual(err["error"]["code"], "not_allowed")
        self.assertEqual(self.post("/api/v1/release")[0], 200)

    def test_params_post_accepts_and_refuses(self):
        status, _, ack = self.post("/api/v1/params", {"k2": 3.5})
        self.assertEqual(status, 200, ack)
        self.assertEqual(self.get("/api/v1/params")[2]["k2"], 3.5)
        status, _, err = self.post("/api/v1/params", {"z_safe": -0.1})
        self.assertEqual(status, 400)
        self.assertEqual(err["error"]["code"], "invalid_param")
        self.assertIn("z_safe = -0.1 m is invalid", err["error"]["message"])
        self.post("/api/v1/params", {"k2": 3.0})

    def test_errors_are_json_with_4xx(self):
        status, _, err = self.post("/api/v1/goal", raw=b"{broken")
        self.assertEqual(status, 400)
        self.assertEqual(err["error"]["code"], "malformed_json")
        status, _, err = self.post("/api/v1/goal", {"x": 1, "y": 2})
        self.assertEqual(status, 400)
        self.assertIn("yaw", err["error"]["message"])
        status, _, err = self.get("/api/v1/nothing")
        self.assertEqual(status, 404)
        self.assertEqual(err["error"]["code"], "not_found")
        status, _, err = self.get("/api/v1/goal")
        self.assertEqual(status, 405)
        status, _, err = self.post("/api/v1/estop", raw=b'{"reason":"' + b"x" * 70000 + b'"}')
        self.assertEqual(status, 413)
        self.assertEqual(err["error"]["code"], "too_large")


if __name__ == "__main__":
    unittest.main()
