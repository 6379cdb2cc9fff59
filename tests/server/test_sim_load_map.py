"""load_map in simulation swaps the simulated world (docs/api.md, load_map): after the `map`
message the simulated laser and the collision check see the new map and the robot stands still.

Oracle: the ROS map_server rules (trinary: p = (255 - v) / 255 for negate 0, occupied above
occupied_thresh, free below free_thresh, unknown between; unknown blocks like occupied, beams
leaving the map return nothing) applied to the PGM files directly, and a ray march written here.
"""
import math
import os
import re
import tempfile
import time
import unittest

from safenav_server import Server

# The repository's test maps (tests/data/maps/SOURCES.md), next to this file's folder.
MAPS = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "data", "maps"))
OLD = ("aws_bookstore", "map.yaml")
NEW = ("turtlebot3_world", "turtlebot3_world.yaml")


class Grid:
    """A ROS map (YAML + P5 PGM) read without safenav code."""

    def __init__(self, folder, yaml_name):
        with open(os.path.join(MAPS, folder, yaml_name)) as f:
            text = f.read()
        field = lambda k: re.search(r"^%s:\s*(.+)$" % k, text, re.M).group(1).strip()
        self.resolution = float(field("resolution"))
        self.ox, self.oy = [float(v) for v in field("origin").strip("[]").split(",")[:2]]
        negate = int(field("negate"))
        occupied, free = float(field("occupied_thresh")), float(field("free_thresh"))
        with open(os.path.join(MAPS, folder, field("image")), "rb") as f:
            data = f.read()
        # P5 header: magic, width, height, maxval, separated by whitespace and # comments.
        tokens, i = [], 0
        while len(tokens) < 4:
            while data[i:i + 1].isspace():
                i += 1
            if data[i:i + 1] == b"#":
                while data[i:i + 1] != b"\n":
                    i += 1
                continue
            j = i
            while not data[j:j + 1].isspace():
                j += 1
            tokens.append(data[i:j])
            i = j
        assert tokens[0] == b"P5" and int(tokens[3]) == 255
        self.width, self.height = int(tokens[1]), int(tokens[2])
        pixels = data[i + 1:i + 1 + self.width * self.height]
        self.blocking = []  # row 0 = bottom of the map (the image's last row)
        for row in range(self.height):
            line = pixels[(self.height - 1 - row) * self.width:(self.height - row) * self.width]
            cells = []
            for v in line:
                p = v / 255.0 if negate else (255 - v) / 255.0
                cells.append(not p < free)  # occupied or unknown
            self.blocking.append(cells)

    def cell(self, x, y):
        c = math.floor((x - self.ox) / self.resolution)
        r = math.floor((y - self.oy) / self.resolution)
        return (c, r) if 0 <= c < self.width and 0 <= r < self.height else None

    def blocked(self, x, y):
        cr = self.cell(x, y)
        return cr is None or self.blocking[cr[1]][cr[0]]

    def clearance(self, x, y, limit=1.5):
        """Distance [m] from (x, y) to the nearest blocking cell centre (brute force)."""
        n = int(limit / self.resolution) + 1
        c0, r0 = self.cell(x, y)
        best = limit
        for r in range(max(0, r0 - n), min(self.height, r0 + n + 1)):
            for c in range(max(0, c0 - n), min(self.width, c0 + n + 1)):
                if self.blocking[r][c]:
                    cx = self.ox + (c + 0.5) * self.resolution
                    cy = self.oy + (r + 0.5) * self.resolution
                    best = min(best, math.hypot(cx - x, cy - y))
        return best

    def ray(self, x, y, angle, range_max, step=0.01):
        """Range to the first blocking cell; None if the beam leaves the map or range_max."""
        dx, dy = math.cos(angle), math.sin(angle)
        t = 0.0
        while t <= range_max:
            cr = self.cell(x + t * dx, y + t * dy)
            if cr is None:
                return None
            if self.blocking[cr[1]][cr[0]]:
                return t
            t += step
        return None


class SimulatedLoadMap(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        config = os.path.join(cls.tmp.name, "safenav.yaml")
        with open(config, "w") as f:
            f.write("maps_root: %s\n" % MAPS)
        cls.server = Server("--config", config, "--map", os.path.join(MAPS, *OLD))
        cls.server.wait_roadmap()
        cls.old, cls.new = Grid(*OLD), Grid(*NEW)

    @classmethod
    def tearDownClass(cls):
        cls.server.stop()
        cls.tmp.cleanup()

    def test_laser_and_collisions_see_the_new_map_and_the_robot_is_stopped(self):
        c = self.server.connect()
        self.addCleanup(c.close)
        ack = c.request({"op": "load_map", "path": "/".join(NEW)})
        self.assertEqual(ack["type"], "ack", ack)
        m = c.next_of("map", timeout=120)
        self.assertEqual((m["width"], m["height"]), (self.new.width, self.new.height))
        time.sleep(0.3)  # a few laser periods: every scan from now on is cast after the swap
        s = c.latest_state(where=lambda s: "scan" in s)

        # Stopped: nothing to drive to, no command, no motion.
        self.assertEqual(s["nav"], "idle")
        self.assertEqual(s["command"], {"v": 0.0, "omega": 0.0})
        self.assertLess(abs(s["velocity"]["v"]), 1e-6)
        self.assertEqual(s["devices"]["base"]["faults"], [])
        # In free space of the new map, with room for the robot.
        self.assertFalse(self.new.blocked(s["pose"]["x"], s["pose"]["y"]))
        self.assertGreater(self.new.clearance(s["pose"]["x"], s["pose"]["y"]), s["robot_radius"])

        # The scan is the new map's: compare every 4th beam with the ray march.
        scan = s["scan"]
        lp = scan["pose"]
        agree_new = agree_old = compared = 0
        for i in range(0, len(scan["ranges"]), 4):
            angle = lp["yaw"] + scan["angle_min"] + i * scan["angle_increment"]
            got = scan["ranges"][i]
            want_new = self.new.ray(lp["x"], lp["y"], angle, scan["range_max"])
            want_old = self.old.ray(lp["x"], lp["y"], angle, scan["range_max"])
            compared += 1
            close = lambda want: (got is None and want is None) or (
                got is not None and want is not None and abs(got - want) < 0.1)
            agree_new += close(want_new)
            agree_old += close(want_old)
        self.assertGreaterEqual(agree_new, 0.95 * compared,
                                "%d of %d beams match the new map (%d the old)"
                                % (agree_new, compared, agree_old))
        self.assertLess(agree_old, 0.5 * compared)  # the maps differ: the check can tell

        # Collisions use the new map: a point blocked in the new map but free in the old one
        # collides; a point free in the new map but blocked in the old one does not.
        def find(pred):
            for r in range(10, self.new.height - 10, 3):
                for col in range(10, self.new.width - 10, 3):
                    x = self.new.ox + (col + 0.5) * self.new.resolution
                    y = self.new.oy + (r + 0.5) * self.new.resolution
                    if pred(x, y):
                        return {"x": x, "y": y, "yaw": 0.0}
            self.fail("no such point on the maps")

        free_new = find(lambda x, y: self.old.blocked(x, y) and not self.new.blocked(x, y)
                        and self.new.clearance(x, y, 0.8) > 0.6)
        ack = c.request({"op": "set_initial_pose", "pose": free_new})
        self.assertEqual(ack["type"], "ack", ack)
        s = c.latest_state(where=lambda s: abs(s["pose"]["x"] - free_new["x"]) < 1e-6)
        time.sleep(0.2)
        s = c.latest_state()
        self.assertEqual(s["devices"]["base"]["faults"], [])

        wall_new = find(lambda x, y: self.new.blocked(x, y) and not self.old.blocked(x, y))
        ack = c.request({"op": "set_initial_pose", "pose": wall_new})
        self.assertEqual(ack["type"], "ack", ack)
        s = c.latest_state(where=lambda s: s["devices"]["base"]["faults"])
        self.assertIn("collision", s["devices"]["base"]["faults"][0])
        self.assertIn("blocking cell", s["devices"]["base"]["faults"][0])


if __name__ == "__main__":
    unittest.main()
