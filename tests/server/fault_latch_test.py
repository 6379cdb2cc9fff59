"""The fault latch through real sockets and ptys (issue #16, defect 5): a real `safenav` drives a
`safenav_device_emulator` (RMP 200 on a pty, SCIP 2.0 laser on TCP) toward a goal; the emulator
then freezes the laser stream for 1 s, or lets the base's pty vanish for 2.1 s (the red team's
two scenarios), and brings the device back. Before the fix the robot drove on by itself once the
data returned (nav `driving` throughout). Now:

* nav goes to `paused` with `fault` naming the device, and an error event says so;
* once the data are back (the device link `ok`, a "press Resume" event), nav stays `paused`, the
  commanded speed stays exactly 0 and the emulator's true speed (an oracle independent of
  safenav) stays 0 for the whole watch window: no motion without an operator;
* `resume` (and only it, nobody else sends anything) makes the robot drive again and reach the goal.

Faults are typed on the emulator's stdin (hardware/tools/device_emulator_control.hpp); safenav
has no test hook. Ephemeral ports, a temp dir, bounded waits, processes always killed.
"""
import sys
import time
import unittest

from full_stack_test import EmulatorStack
from safenav_server import distance

# How long the test watches a restored device for motion nobody asked for: longer than the
# 1.66 s after which the red team saw the robot above 0.2 m/s again.
WATCH_AFTER_RETURN = 2.5
# Slower than this the emulated base is at rest [m/s, rad/s] (its true speed, not odometry).
AT_REST = 0.01
MOVING = 0.1


class FaultLatchOnEmulators(EmulatorStack):
    def start_driving(self):
        """Sends a goal 3.5 m ahead of the start (open floor of the depot) and returns the client
        and the goal once the emulated base is truly moving."""
        self.server.wait_roadmap(timeout=120)
        c = self.server.connect()
        self.addCleanup(c.close)
        start = c.latest_state(timeout=20, where=lambda s: "scan" in s)["pose"]
        goal = {"x": start["x"] + 3.5, "y": start["y"], "yaw": 0.0}
        self.assertEqual(c.request({"op": "goal", "pose": goal})["type"], "ack")
        self.wait_until("the base moving at > %g m/s" % MOVING,
                        lambda: (self.emu.latest() or [0] * 6)[4] > MOVING, 30)
        c.latest_state(timeout=10, where=lambda s: s["nav"] == "driving")
        return c, goal

    def assert_paused_by(self, c, fault, device_words, since):
        """nav paused with `fault`, and the error event that says so names the device; `since`
        is the last state frame before the fault."""
        paused = c.latest_state(timeout=10, where=lambda s: s["nav"] == "paused")
        self.assertEqual(paused["fault"], fault, paused)
        first = next(s for s in c.states_after(since["seq"]) if s["nav"] == "paused")
        print("%s: nav paused %.2f s (server time) after the last frame before the fault" % (
            fault, first["t"] - since["t"]), file=sys.stderr)
        event = c.next_of("event", timeout=10,
                          where=lambda m: m["level"] == "error" and "paused" in m["message"])
        for word in device_words:
            self.assertIn(word, event["message"])
        self.assertIn("resume", event["message"].lower())

    def assert_no_motion_without_an_operator(self, c, fault):
        """From the device's return on: paused, command exactly 0, true speed 0, for the window."""
        back = time.monotonic()
        first = c.latest_state(timeout=10)
        time.sleep(WATCH_AFTER_RETURN)
        watched = c.states_after(first["seq"] - 1)
        self.assertGreater(len(watched), 10, "too few state frames to judge")
        for s in watched:
            self.assertEqual(s["nav"], "paused", s["nav"])
            self.assertEqual(s["fault"], fault)
            self.assertEqual((s["command"]["v"], s["command"]["omega"]), (0.0, 0.0),
                             "a command without an operator")
        true = self.emu.since(back)
        self.assertGreater(len(true), 10)
        fastest = max(max(abs(t[4]), abs(t[5])) for t in true)
        self.assertLess(fastest, AT_REST, "the emulated base moved by itself")
        print("%s: %d state frames over %.1f s after the device returned, all paused with command "
              "0; fastest true speed %.4f (m/s or rad/s)" % (fault, len(watched), WATCH_AFTER_RETURN,
                                                             fastest), file=sys.stderr)
        # The HTTP API tells the same story.
        status, _, state = self.server.http("GET", "/api/v1/state")
        self.assertEqual(status, 200)
        self.assertEqual((state["nav"], state["fault"]), ("paused", fault))

    def resume_and_reach(self, c, goal):
        reply = c.request({"op": "resume"})
        self.assertEqual(reply["type"], "ack", reply)
        driving = c.latest_state(timeout=10, where=lambda s: s["nav"] in ("driving", "planning"))
        self.assertIsNone(driving["fault"])
        self.wait_until("the base moving again after resume",
                        lambda: (self.emu.latest() or [0] * 6)[4] > MOVING, 30)
        done = c.latest_state(timeout=90, where=lambda s: s["nav"] in ("reached", "failed"))
        self.assertEqual(done["nav"], "reached", done)
        tol = next(p for p in c.hello["params_schema"]
                   if p["name"] == "goal_position_tolerance")["value"]
        self.assertLessEqual(distance(done["pose"], goal), tol + 0.02)
        self.assertFalse(any(s[6] for s in self.emu.since(0)), "collision in the emulator")

    def test_laser_frozen_for_a_second_pauses_until_resume(self):
        c, goal = self.start_driving()
        before = c.states_after(0)[-1]
        frozen = time.monotonic()
        self.emu.control("laser stall on")
        time.sleep(max(0.0, 1.0 - (time.monotonic() - frozen)))
        self.emu.control("laser stall off")
        self.assert_paused_by(c, "laser scan stale", ["laser"], before)
        # The scans come back (the driver's link is ok, new scans arrive) ...
        c.next_of("event", timeout=20,
                  where=lambda m: m["message"].startswith("laser scans are arriving again"))
        seq = c.latest_state(timeout=10, where=lambda s: "scan" in s)["scan"]["seq"]
        c.latest_state(timeout=10, where=lambda s: "scan" in s and s["scan"]["seq"] > seq and
                       s["devices"]["laser"]["link"] == "ok")
        # ... and nothing moves until the operator says so.
        self.assert_no_motion_without_an_operator(c, "laser scan stale")
        self.resume_and_reach(c, goal)

    def test_base_link_lost_for_two_seconds_pauses_until_resume(self):
        c, goal = self.start_driving()
        before = c.states_after(0)[-1]
        self.emu.control("rmp disconnect 2.1")
        c.latest_state(timeout=10,
                       where=lambda s: s["devices"]["base"]["link"] in ("lost", "connecting"))
        self.assert_paused_by(c, "base link lost", ["base link"], before)
        # The pty comes back, the driver reconnects and the odometry flows again ...
        c.next_of("event", timeout=20,
                  where=lambda m: m["message"].startswith("base link restored"))
        c.latest_state(timeout=10, where=lambda s: s["devices"]["base"]["link"] == "ok")
        # ... and nothing moves until the operator says so.
        self.assert_no_motion_without_an_operator(c, "base link lost")
        self.resume_and_reach(c, goal)


if __name__ == "__main__":
    unittest.main()
