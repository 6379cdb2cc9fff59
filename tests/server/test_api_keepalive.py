"""Control-lease keep-alive over WebSocket ping/pong (docs/api.md "Keep-alive", RFC 6455 5.5.2).

The server pings every session about once a second; a pong renews the holder's lease. A holder
that vanishes (process frozen, never reads, or reads but ignores pings) sends no pong, so its
lease expires after the heartbeat timeout (3 s) and the robot is paused with zero command.
Frames are read here with websocket-client's recv_frame(), which does not answer pings by
itself, so each test decides whether a pong goes back.
"""
import json
import os
import signal
import subprocess
import sys
import threading
import time
import unittest

import websocket

from safenav_server import SUBPROTOCOL, ServerTestCase

HEARTBEAT_TIMEOUT_S = 3.0  # docs/security.md: lease heartbeat timeout


class RawHolder:
    """A session that drains every frame in a thread and answers pings only if told to."""

    def __init__(self, port, answer_pings):
        self.ws = websocket.create_connection("ws://127.0.0.1:%d/ws" % port,
                                              subprotocols=[SUBPROTOCOL], timeout=10)
        self.hello = json.loads(self.ws.recv_frame().data)
        self.answer_pings = answer_pings
        self.pings = 0
        self.replies = []
        self.stop = False
        self.thread = threading.Thread(target=self._drain, daemon=True)
        self.thread.start()

    def _drain(self):
        try:
            while not self.stop:
                frame = self.ws.recv_frame()
                if frame.opcode == websocket.ABNF.OPCODE_PING:
                    self.pings += 1
                    if self.answer_pings:
                        self.ws.pong(frame.data)
                elif frame.opcode == websocket.ABNF.OPCODE_TEXT:
                    m = json.loads(frame.data)
                    if m.get("type") in ("ack", "error"):
                        self.replies.append(m)
                elif frame.opcode == websocket.ABNF.OPCODE_CLOSE:
                    return
        except Exception:
            pass

    def close(self):
        self.stop = True
        try:
            self.ws.close()
        except Exception:
            pass


class LeaseKeepAlive(ServerTestCase):
    def setUp(self):
        self.watcher = self.server.connect()
        self.addCleanup(self.watcher.close)
        self.watcher.request({"op": "release"})
        self.watcher.request({"op": "cancel"})
        self.watcher.request({"op": "lease_release"})
        self.watcher.latest_state(timeout=10, where=lambda s: s["control"]["holder"] is None)

    def goal_near(self, dx, dy):
        pose = self.watcher.latest_state()["pose"]
        return {"x": pose["x"] + dx, "y": pose["y"] + dy, "yaw": 0.0}

    def drive_with(self, holder):
        holder.ws.send(json.dumps({"op": "goal", "id": 1, "pose": self.goal_near(2.0, 0.5)}))
        self.watcher.latest_state(
            timeout=30, where=lambda s: s["control"]["session"] == holder.hello["session"]
            and s["nav"] == "driving")

    def assert_lease_expires_and_robot_stops(self):
        ev = self.watcher.next_of("event", timeout=5 + HEARTBEAT_TIMEOUT_S,
                                  where=lambda m: "control lease" in m["message"])
        self.assertIn("robot paused", ev["message"])
        s = self.watcher.latest_state(timeout=5, where=lambda s: s["control"]["holder"] is None)
        self.assertIn(s["nav"], ("paused", "idle"))
        s = self.watcher.latest_state(
            timeout=5, where=lambda s: abs(s["command"]["v"]) < 1e-9 and
            abs(s["command"]["omega"]) < 1e-9)
        self.assertIn(s["nav"], ("paused", "idle"))

    def test_server_pings_and_a_holder_that_answers_keeps_the_lease(self):
        holder = RawHolder(self.server.port, answer_pings=True)
        self.addCleanup(holder.close)
        self.assertEqual(self.watcher.request({"op": "lease_acquire"})["type"], "ack")
        self.watcher.request({"op": "lease_release"})
        holder.ws.send(json.dumps({"op": "lease_acquire", "id": 7}))
        self.watcher.latest_state(
            timeout=10, where=lambda s: s["control"]["session"] == holder.hello["session"])
        time.sleep(2 * HEARTBEAT_TIMEOUT_S)  # sends nothing but pongs all this time
        self.assertGreaterEqual(holder.pings, 3, "about one ping a second expected")
        s = self.watcher.latest_state()
        self.assertEqual(s["control"]["session"], holder.hello["session"])

    def test_holder_that_reads_but_ignores_pings_loses_the_lease(self):
        # Draining state frames alone is not a heartbeat: only pongs (or commands) are.
        holder = RawHolder(self.server.port, answer_pings=False)
        self.addCleanup(holder.close)
        self.drive_with(holder)
        self.assert_lease_expires_and_robot_stops()
        self.assertGreater(holder.pings, 0)

    def test_frozen_holder_process_loses_the_lease_and_the_robot_stops(self):
        # The holder's process stops (SIGSTOP): its TCP connection stays open and the kernel
        # keeps acknowledging, exactly like a laptop that went to sleep on Wi-Fi.
        code = (
            "import json, sys, websocket\n"
            "ws = websocket.create_connection(sys.argv[1], subprotocols=[sys.argv[2]])\n"
            "print(json.loads(ws.recv())['session'], flush=True)\n"
            "m = {}\n"
            "while m.get('type') != 'state': m = json.loads(ws.recv())\n"
            "p = m['pose']\n"
            "goal = {'x': p['x'] + 2.0, 'y': p['y'] + 0.5, 'yaw': 0.0}\n"
            "ws.send(json.dumps({'op': 'goal', 'id': 1, 'pose': goal}))\n"
            "while True: ws.recv()\n")
        proc = subprocess.Popen(
            [sys.executable, "-c", code, "ws://127.0.0.1:%d/ws" % self.server.port, SUBPROTOCOL],
            stdout=subprocess.PIPE, text=True)
        self.addCleanup(proc.stdout.close)
        self.addCleanup(proc.wait)
        self.addCleanup(proc.kill)
        self.addCleanup(os.kill, proc.pid, signal.SIGCONT)
        session = proc.stdout.readline().strip()
        self.watcher.latest_state(timeout=30, where=lambda s: s["control"]["session"] == session
                                  and s["nav"] == "driving")
        time.sleep(HEARTBEAT_TIMEOUT_S + 1)  # it reads, so websocket-client answers the pings
        s = self.watcher.latest_state()
        self.assertEqual(s["control"]["session"], session)
        os.kill(proc.pid, signal.SIGSTOP)
        self.assert_lease_expires_and_robot_stops()


if __name__ == "__main__":
    unittest.main()
