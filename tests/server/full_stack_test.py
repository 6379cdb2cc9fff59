"""Full stack on the device emulators: safenav drives the RMP 200 and reads the SCIP laser of
one `safenav_device_emulator` world over the real wire formats (pty + TCP), reaches a goal, and
after `kill -9` the base stops on its own command timeout (0.4 s, RMP 200 firmware).

The oracle is the emulator's own "true pose ... v= w=" status line, independent of safenav's
odometry and telemetry. Ephemeral ports, a temp dir, bounded waits, processes always killed.
"""
import math
import os
import re
import signal
import subprocess
import tempfile
import threading
import time
import unittest

from safenav_server import Server, distance, stop_process, wait_for

STATUS = re.compile(r"true pose x=(\S+) y=(\S+) yaw=(\S+) v=(\S+) w=(\S+)(.*)")


class Emulator:
    """A safenav_device_emulator whose status lines are collected on a thread; control() types
    its run-time fault commands (hardware/tools/device_emulator_control.hpp) on its stdin."""

    def __init__(self, binary, map_yaml, link):
        self.proc = subprocess.Popen(
            [binary, "--map", map_yaml, "--rmp-link", link, "--laser-port", "0",
             "--status-period", "0.05"],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        self.lock = threading.Condition()
        self.status = []  # (monotonic t, x, y, yaw, v, w, collision text)
        self.lines = []
        self.replies = []  # "control: ..." answers to control()
        self.run_line = None
        ready = threading.Event()

        def reader():
            for line in self.proc.stdout:
                with self.lock:
                    self.lines.append(line)
                    self.lines = self.lines[-50:]
                m = STATUS.search(line)
                if line.startswith("control:"):
                    with self.lock:
                        self.replies.append(line.strip())
                        self.lock.notify_all()
                elif m:
                    with self.lock:
                        self.status.append((time.monotonic(), *map(float, m.groups()[:5]),
                                            m.group(6).strip()))
                elif "run: safenav" in line:
                    self.run_line = line
                    ready.set()
            ready.set()

        threading.Thread(target=reader, daemon=True).start()
        if not ready.wait(30) or self.run_line is None:
            self.stop()
            raise RuntimeError("emulator did not start: " + "".join(self.lines))
        m = re.search(r"--base (\S+) --laser (\S+)", self.run_line)
        self.base_spec, self.laser_spec = m.group(1), m.group(2)
        p = re.search(r"start pose (\S+),(\S+),(\S+)", "".join(self.lines))
        self.start_pose = [float(v) for v in p.groups()]

    def latest(self):
        with self.lock:
            return self.status[-1] if self.status else None

    def since(self, t):
        with self.lock:
            return [s for s in self.status if s[0] >= t]

    def control(self, command, timeout=10):
        """Sends one fault command and returns its "control: ok ..." reply (fails on an error)."""
        with self.lock:
            seen = len(self.replies)
        self.proc.stdin.write(command + "\n")
        self.proc.stdin.flush()
        deadline = time.monotonic() + timeout
        with self.lock:
            while len(self.replies) == seen:
                left = deadline - time.monotonic()
                if left <= 0:
                    raise AssertionError("the emulator did not answer %r" % command)
                self.lock.wait(left)
            reply = self.replies[seen]
        if not reply.startswith("control: ok"):
            raise AssertionError("the emulator refused %r: %s" % (command, reply))
        return reply

    def stop(self):
        stop_process(self.proc)
        try:
            self.proc.stdin.close()
        except OSError:
            pass  # it died with our last command unread
        self.proc.stdout.close()


class EmulatorStack(unittest.TestCase):
    """A safenav driving one safenav_device_emulator (self.emu, self.server); no tests."""

    def setUp(self):
        binary = os.environ.get("SAFENAV_DEVICE_EMULATOR")
        if not binary:
            self.skipTest("SAFENAV_DEVICE_EMULATOR is not set (ctest sets it)")
        self.tmp = tempfile.TemporaryDirectory(prefix="safenav_full_stack_")
        self.addCleanup(self.tmp.cleanup)
        self.map_yaml = os.path.join(os.environ["SAFENAV_SOURCE_DIR"], "maps", "default",
                                     "depot.yaml")
        self.emu = Emulator(binary, self.map_yaml, os.path.join(self.tmp.name, "rmp0"))
        self.addCleanup(self.emu.stop)
        # The exact spelling the emulator prints.
        self.assertTrue(self.emu.base_spec.startswith("rmp:"), self.emu.base_spec)
        self.assertTrue(self.emu.laser_spec.startswith("scip-tcp:127.0.0.1:"), self.emu.laser_spec)
        x, y, yaw = self.emu.start_pose
        self.server = Server("--map", self.map_yaml, "--base", self.emu.base_spec,
                             "--laser", self.emu.laser_spec,
                             "--initial-pose", str(x), str(y), str(yaw))
        self.addCleanup(self.server.stop)

    def wait_until(self, what, predicate, timeout):
        try:
            return wait_for(predicate, timeout, what)
        except AssertionError:
            self.fail("%s within %g s; emulator: %s; safenav stderr: %s" % (
                what, timeout, self.emu.latest(), "".join(self.server.stderr_lines[-10:])))


class FullStackOnEmulators(EmulatorStack):
    def test_goal_reached_then_base_stops_itself_after_kill(self):
        self.server.wait_roadmap(timeout=120)
        c = self.server.connect()
        self.addCleanup(c.close)
        s = c.latest_state(timeout=20, where=lambda s: "scan" in s)
        self.assertNotEqual(s["devices"]["base"]["mode"], "simulated")
        # The emulated base reports its battery over the wire (0x0400-0x0407), in volts.
        self.assertGreater(s["devices"]["base"]["battery_voltage"], 40.0)
        self.assertGreater(len(s["scan"]["ranges"]), 100)
        start = s["pose"]
        x0, y0 = self.emu.start_pose[:2]
        self.assertLess(math.hypot(start["x"] - x0, start["y"] - y0), 0.05)

        goal = {"x": start["x"] + 1.0, "y": start["y"] + 0.5, "yaw": 0.6}
        self.assertEqual(c.request({"op": "goal", "pose": goal})["type"], "ack")
        done = c.latest_state(timeout=90, where=lambda s: s["nav"] in ("reached", "failed"))
        self.assertEqual(done["nav"], "reached", done)
        tol = next(p for p in c.hello["params_schema"]
                   if p["name"] == "goal_position_tolerance")["value"]
        self.assertLessEqual(distance(done["pose"], goal), tol + 0.02)
        # The emulator's true pose agrees with safenav's (odometry over the real RMP frames).
        time.sleep(0.3)
        true = self.emu.latest()
        self.assertLessEqual(math.hypot(true[1] - goal["x"], true[2] - goal["y"]), tol + 0.1,
                             true)
        self.assertLessEqual(math.hypot(true[1] - done["pose"]["x"], true[2] - done["pose"]["y"]),
                             0.1, true)
        self.assertFalse(any(s[6] for s in self.emu.since(0)), "collision in the emulator")

        # Drive again and kill safenav mid-motion: nothing tells the base to stop but its own
        # command timeout.
        here = c.latest_state()["pose"]
        back = {"x": here["x"] - 1.0, "y": here["y"] - 0.5, "yaw": 0.0}
        self.assertEqual(c.request({"op": "goal", "pose": back})["type"], "ack")
        self.wait_until("the base moving at > 0.1 m/s",
                        lambda: (self.emu.latest() or [0] * 6)[4] > 0.1, 30)
        c.close()
        os.kill(self.server.proc.pid, signal.SIGKILL)
        self.server.proc.wait(timeout=10)
        killed = time.monotonic()
        moving = self.emu.latest()
        self.assertGreater(abs(moving[4]), 0.05, moving)

        def stopped():
            tail = self.emu.since(killed)
            return len(tail) >= 10 and all(abs(s[4]) < 1e-3 and abs(s[5]) < 1e-3
                                           for s in tail[-10:])

        self.wait_until("the base stopped by its command timeout", stopped, 10)
        tail = self.emu.since(killed)[-10:]
        self.assertLess(math.hypot(tail[-1][1] - tail[0][1], tail[-1][2] - tail[0][2]), 1e-3)


if __name__ == "__main__":
    unittest.main()
