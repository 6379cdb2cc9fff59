"""Issue #16: the holes a red team found, each shown through real sockets against a running
safenav (simulation). One class per server configuration; each test names its defect.

Written against docs/security.md and docs/api.md; raw HTTP is written by hand (socket) where a
client library would normalise the framing away.
"""
import http.client
import json
import os
import socket
import subprocess
import tempfile
import threading
import time
import unittest
import urllib.request

import websocket

from safenav_server import SUBPROTOCOL, ServerTestCase, log_records, wait_for, write_token_file


def raw_http(port, request, timeout=5):
    """Sends `request` (bytes) on a fresh connection; returns everything read until close or
    timeout, decoded."""
    with socket.create_connection(("127.0.0.1", port), timeout=timeout) as s:
        s.sendall(request)
        chunks = []
        try:
            while True:
                data = s.recv(65536)
                if not data:
                    break
                chunks.append(data)
        except socket.timeout:
            pass
    return b"".join(chunks).decode("latin-1")


def status_codes(response):
    """The status codes of every HTTP response in `response`, in order."""
    return [int(line.split()[1]) for line in response.split("\r\n") if line.startswith("HTTP/1.")]


class Loopback(ServerTestCase):
    """Default loopback mode (no tokens): the Origin and Host checks are the only defence."""

    def test_d2_an_origin_too_long_to_read_is_refused(self):
        host = "a" * 240 + ".evil.example"  # 253 characters: a valid DNS name
        # (refused in the handshake: lws closes the connection)
        with self.assertRaises((websocket.WebSocketException, OSError)):
            websocket.create_connection(
                "ws://127.0.0.1:%d/ws" % self.server.port, subprotocols=[SUBPROTOCOL],
                origin="http://%s:%d" % (host, self.server.port), timeout=5)
        # Still far below the refusal: the server's own origin connects.
        c = self.connect(origin="http://127.0.0.1:%d" % self.server.port)
        self.assertEqual(c.hello["type"], "hello")

    def test_d3_http_refuses_a_foreign_origin_and_a_foreign_host(self):
        port = self.server.port
        status, _, err = self.server.http("POST", "/api/v1/cancel", body={},
                                          headers={"Origin": "http://evil.example"})
        self.assertEqual(status, 403, err)
        self.assertIn("origin", err["error"]["message"])
        # DNS rebinding: the page's own origin, but the Host is the attacker's name.
        for method, path, body in (("GET", "/api/v1/state", None),
                                   ("POST", "/api/v1/params", {"z_safe": 0.05})):
            status, _, err = self.server.http(method, path, body=body,
                                              headers={"Host": "evil.example:%d" % port})
            self.assertEqual(status, 403, (path, err))
            self.assertIn("host", err["error"]["message"])
        status, _, p = self.server.http("GET", "/api/v1/params")
        self.assertNotEqual(p["z_safe"], 0.05)
        # The server's own names still work.
        for host in ("127.0.0.1:%d" % port, "localhost:%d" % port):
            self.assertEqual(self.server.http("GET", "/api/v1/health", headers={"Host": host})[0],
                             200)
        self.assertEqual(self.server.http("POST", "/api/v1/cancel", body={},
                                          headers={"Origin": "http://localhost:%d" % port})[0],
                         200)

    def test_d3_websocket_refuses_a_foreign_host(self):
        with self.assertRaises((websocket.WebSocketException, OSError)):
            websocket.create_connection("ws://127.0.0.1:%d/ws" % self.server.port,
                                        subprotocols=[SUBPROTOCOL],
                                        host="evil.example:%d" % self.server.port, timeout=5)

    def test_d3_static_files_refuse_a_foreign_host(self):
        response = raw_http(self.server.port,
                            b"GET /index.html HTTP/1.1\r\nHost: evil.example:%d\r\n\r\n"
                            % self.server.port)
        self.assertEqual(status_codes(response), [403], response[:200])
        self.assertNotIn("<title>safenav", response.lower())
        response = raw_http(self.server.port,
                            b"GET /index.html HTTP/1.1\r\nHost: 127.0.0.1:%d\r\n"
                            b"Connection: close\r\n\r\n" % self.server.port)
        self.assertIn("<title>safenav", response.lower())


class WithTokens(ServerTestCase):
    """A token file: alice operates, wall is a viewer."""

    wait_for_roadmap = False

    @classmethod
    def server_arguments(cls, folder):
        path, cls.tokens = write_token_file(
            folder, {"alice": ["operator", "tuner"], "wall": ["viewer"]})
        cls.log_dir = os.path.join(folder, "log")
        return ("--tokens", path, "--log-dir", cls.log_dir)

    @classmethod
    def setUpClass(cls):
        super().setUpClass()
        bearer = {"Authorization": "Bearer " + cls.tokens["wall"]}
        wait_for(lambda: cls.server.http("GET", "/api/v1/health", headers=bearer)[2]
                 .get("roadmap_ready"), 120, "the roadmap")

    def authed(self, name):
        c = self.connect()
        ack = c.request({"op": "auth", "token": self.tokens[name]})
        self.assertEqual(ack["type"], "ack", ack)
        return c

    def setUp(self):
        c = self.authed("alice")
        c.request({"op": "release"})
        c.request({"op": "cancel"})
        c.request({"op": "lease_release"})
        c.close()

    def test_d1_http_traffic_does_not_cancel_the_lease_expiry_stop(self):
        # A holder that stops reading (and so answering pings) goes silent mid-goal.
        silent = websocket.create_connection("ws://127.0.0.1:%d/ws" % self.server.port,
                                             subprotocols=[SUBPROTOCOL], timeout=10)
        self.addCleanup(silent.close)
        json.loads(silent.recv())
        silent.send(json.dumps({"op": "auth", "token": self.tokens["alice"]}))
        watcher = self.authed("wall")
        pose = watcher.latest_state()["pose"]
        silent.send(json.dumps({"op": "goal",
                                "pose": {"x": pose["x"] + 3.0, "y": pose["y"], "yaw": 0.0}}))
        watcher.latest_state(timeout=30, where=lambda s: s["nav"] == "driving")
        # Token-less GETs (403) and a viewer's dashboard, as fast as they go, until the stop.
        stop = threading.Event()

        def hammer(headers):
            conn = http.client.HTTPConnection("127.0.0.1", self.server.port, timeout=5)
            while not stop.is_set():
                conn.request("GET", "/api/v1/health", headers=headers)
                conn.getresponse().read()
            conn.close()

        threads = [threading.Thread(target=hammer, args=(h,), daemon=True)
                   for h in ({}, {}, {}, {"Authorization": "Bearer " + self.tokens["wall"]})]
        for t in threads:
            t.start()
        try:
            ev = watcher.next_of("event", timeout=15,
                                 where=lambda m: "control lease" in m["message"])
            self.assertIn("robot paused", ev["message"])
            s = watcher.latest_state(timeout=5, where=lambda s: s["nav"] == "paused")
            self.assertIsNone(s["control"]["holder"])
        finally:
            stop.set()
            for t in threads:
                t.join(timeout=10)


    def test_d7_reauthenticating_as_a_viewer_ends_the_lease(self):
        c = self.authed("alice")
        self.assertEqual(c.request({"op": "lease_acquire"})["type"], "ack")
        watcher = self.authed("wall")
        watcher.latest_state(where=lambda s: s["control"]["holder"] == "alice")
        ack = c.request({"op": "auth", "token": self.tokens["wall"]})
        self.assertEqual(ack["type"], "ack", ack)
        self.assertIsNone(ack["result"]["control"]["holder"], ack)
        ev = watcher.next_of("event", where=lambda m: "re-authenticated" in m["message"])
        self.assertIn("robot paused", ev["message"])
        s = watcher.latest_state(where=lambda s: s["control"]["holder"] is None)
        self.assertIsNone(s["control"]["session"])

    def test_d8_a_refused_goal_does_not_take_control(self):
        c = self.authed("alice")
        self.assertEqual(c.request({"op": "estop", "reason": "test"})["type"], "ack")
        c.latest_state(where=lambda s: s["estop"]["engaged"])
        err = c.request({"op": "goal", "pose": {"x": 1.0, "y": 1.0, "yaw": 0.0}})
        self.assertEqual(err["type"], "error", err)
        s = c.latest_state()
        self.assertIsNone(s["control"]["holder"], "the refused goal took control")
        # Taking control explicitly and releasing still works.
        self.assertEqual(c.request({"op": "lease_acquire"})["type"], "ack")
        self.assertEqual(c.request({"op": "release"})["type"], "ack")

    def test_d12_anyone_may_stop_over_http_too(self):
        status, _, ack = self.server.http("POST", "/api/v1/estop", body={"reason": "stranger"})
        self.assertEqual(status, 200, ack)
        bearer = {"Authorization": "Bearer " + self.tokens["wall"]}
        wait_for(lambda: self.server.http("GET", "/api/v1/state", headers=bearer)[2]
                 .get("estop", {}).get("engaged"), 5, "the stop in the state")
        # Driving still needs a token.
        status, _, err = self.server.http("POST", "/api/v1/goal", body={"x": 1, "y": 1, "yaw": 0})
        self.assertEqual(status, 403, err)

    def test_d12_unauthenticated_sessions_per_peer_are_capped(self):
        strangers = [self.connect() for _ in range(16)]
        with self.assertRaises(Exception):
            self.server.connect()
        strangers[0].close()
        time.sleep(0.5)
        again = self.connect()  # a place freed
        # An authenticated session does not count against the cap.
        ack = again.request({"op": "auth", "token": self.tokens["wall"]})
        self.assertEqual(ack["type"], "ack")
        self.connect()


class Floods(ServerTestCase):
    """Audit-log floods and token guessing (tokens on, a run log on disk)."""

    wait_for_roadmap = False

    @classmethod
    def server_arguments(cls, folder):
        path, cls.tokens = write_token_file(folder, {"alice": ["operator", "tuner"]})
        cls.log_dir = os.path.join(folder, "log")
        return ("--tokens", path, "--log-dir", cls.log_dir)

    def audit_bytes(self):
        total = 0
        for name in os.listdir(self.log_dir):
            with open(os.path.join(self.log_dir, name)) as f:
                for line in f:
                    if '"type":"audit"' in line:
                        total += len(line)
        return total

    def test_d4_a_refused_flood_is_bounded_counted_and_closed(self):
        url = "ws://127.0.0.1:%d/ws" % self.server.port
        ws = websocket.create_connection(url, subprotocols=[SUBPROTOCOL], timeout=10)
        self.addCleanup(ws.close)
        json.loads(ws.recv())
        big = json.dumps({"op": "set_params", "values": {"z_safe": 0.3, "x" * 60000: 1}})
        closed = False
        sent = 0
        try:
            for sent in range(1, 1201):
                ws.send(big)
        except Exception:
            closed = True
        if not closed:
            # Drain the replies until the server hangs up (pings keep recv() from timing out:
            # bound the wait by a deadline instead).
            ws.settimeout(5)
            deadline = time.monotonic() + 20
            try:
                while time.monotonic() < deadline:
                    opcode, _ = ws.recv_data(control_frame=True)
                    if opcode == websocket.ABNF.OPCODE_CLOSE:
                        closed = True
                        break
            except websocket.WebSocketTimeoutException:
                pass  # silent but open
            except Exception:
                closed = True  # the connection went away
            closed = closed or not ws.connected
        self.assertTrue(closed, "a session refused 1200 times in a row stayed open")
        time.sleep(2.5)  # the aggregate records are written once a second
        records = log_records(self.log_dir, "audit")
        self.assertLess(len(records), 700, "one record per refused message")
        self.assertLess(self.audit_bytes(), 2_000_000)
        for r in records:
            self.assertLess(len(json.dumps(r)), 4096, r.get("op"))
        self.assertTrue([r for r in records if r["op"] == "close"], "no record of the close")

    def test_d6_token_guessing_is_limited_per_peer_and_audited_in_aggregate(self):
        conn = http.client.HTTPConnection("127.0.0.1", self.server.port, timeout=5)
        codes = []
        for i in range(60):
            conn.request("GET", "/api/v1/health", headers={"Authorization": "Bearer guess%d" % i})
            r = conn.getresponse()
            r.read()
            codes.append(r.status)
        conn.close()
        self.assertIn(429, codes, codes)
        self.assertLess(codes.count(403), 20, "more than a burst of guesses was checked")
        # Several WebSocket sessions from the same address share the budget.
        sessions = [self.connect() for _ in range(4)]
        replies = [c.request({"op": "auth", "token": "guess"}) for c in sessions for _ in range(3)]
        self.assertTrue(all(m.get("code") == "rate_limited" for m in replies), replies)
        # The right token is refused only while the budget is spent, then works.
        time.sleep(1.0)
        ack = sessions[0].request({"op": "auth", "token": self.tokens["alice"]})
        self.assertEqual(ack["type"], "ack", ack)

        def aggregate():
            recs = [r for r in log_records(self.log_dir, "audit", "auth")
                    if "failed" in (r.get("new") or {})]
            return recs if sum(r["new"]["failed"] for r in recs) >= 60 else None

        recs = wait_for(aggregate, 5, "aggregate auth-failure records")
        self.assertLess(len(recs), 20, "failed authentications were written one by one")


class FramingAndInput(ServerTestCase):
    """Loopback without tokens: HTTP framing, static files, command input."""

    def test_d10_duplicate_content_length_is_refused(self):
        body = b'{}'
        second = b"POST /api/v1/estop HTTP/1.1\r\nHost: 127.0.0.1\r\n" \
                 b"Content-Type: application/json\r\nContent-Length: 2\r\n\r\n{}"
        request = (b"POST /api/v1/cancel HTTP/1.1\r\nHost: 127.0.0.1:%d\r\n"
                   b"Content-Type: application/json\r\nContent-Length: 2\r\n"
                   b"Content-Length: %d\r\n\r\n" % (self.server.port, len(body) + len(second))
                   + body + second)
        response = raw_http(self.server.port, request)
        self.assertEqual(status_codes(response), [400], response)
        self.assertIn("Content-Length", response)
        _, _, s = self.server.http("GET", "/api/v1/state")
        self.assertFalse(s["estop"]["engaged"], "the smuggled request ran")

    def test_d12_only_the_ui_is_served(self):
        for path in ("/package.json", "/package-lock.json",
                     "/node_modules/playwright-core/package.json"):
            status, _, _ = self.server.http("GET", path)
            self.assertEqual(status, 404, path)
        for path in ("/", "/index.html", "/style.css", "/favicon.svg", "/js/main.js",
                     "/js/layers/scan_layer.js", "/vendor/uplot/uPlot.esm.js"):
            status, _, _ = self.server.http("GET", path)
            self.assertEqual(status, 200, path)

    def test_d12_duplicate_keys_and_non_physical_values_are_refused(self):
        c = self.connect()
        c.send('{"op":"cancel","op":"estop","id":"dup"}')
        err = c.next_of("error", where=lambda m: m.get("code") == "malformed_json")
        self.assertIn("twice", err["message"])
        self.assertFalse(c.latest_state()["estop"]["engaged"])
        status, _, err = self.server.http("POST", "/api/v1/estop",
                                          raw=b'{"reason":"a","reason":"b"}')
        self.assertEqual(status, 400, err)
        for cmd in ({"op": "goal", "pose": {"x": 1.0, "y": 0.0, "yaw": 1e308}},
                    {"op": "set_params", "values": {"z_safe": 1e-320}},
                    {"op": "set_params", "values": {"z_safe": -0.0}}):
            err = c.request(cmd)
            self.assertEqual(err["type"], "error", (cmd, err))
        _, _, p = self.server.http("GET", "/api/v1/params")
        self.assertGreater(p["z_safe"], 1e-3)


class Listen(unittest.TestCase):
    def test_d9_listen_localhost_listens_and_other_names_are_refused(self):
        from safenav_server import Server
        server = Server("--listen", "localhost")
        try:
            self.assertEqual(server.http("GET", "/api/v1/health")[0], 200)
        finally:
            server.stop()
        proc = subprocess.run([os.environ["SAFENAV_BIN"], "--port", "0", "--listen",
                               "robot.invalid"], capture_output=True, text=True, timeout=60)
        self.assertNotEqual(proc.returncode, 0)
        self.assertIn("numeric IP address", proc.stderr + proc.stdout)


class MissionBounds(unittest.TestCase):
    def run_mission(self, text, timeout=120):
        binary = os.environ["SAFENAV_MISSION_BIN"]
        with tempfile.TemporaryDirectory() as folder:
            path = os.path.join(folder, "m.yaml")
            with open(path, "w") as f:
                f.write(text)
            source = os.environ["SAFENAV_SOURCE_DIR"]
            return subprocess.run(
                [binary, "--offline", "--map",
                 os.path.join(source, "tests", "data", "maps", "aws_bookstore", "map.yaml"), path],
                capture_output=True, text=True, timeout=timeout)

    def test_d11_absurd_missions_are_bad_input(self):
        many = "goals:\n" + "".join("  - {x: 0, y: 0}\n" for _ in range(70000))  # > 1 MiB
        for text, what in ((many, "too large"), ("steps:\n  - wait: 1e308\n", "wait"),
                           ("timeout: 1e308\nsteps:\n  - wait: 1\n", "timeout"),
                           ("goals:\n" + "  - {x: 0, y: 0}\n" * 1001, "steps is too many")):
            start = time.monotonic()
            proc = self.run_mission(text, timeout=30)
            self.assertEqual(proc.returncode, 2, (what, proc.stderr[-300:]))
            self.assertIn(what, proc.stderr)
            self.assertLess(time.monotonic() - start, 20)

    def test_d11_the_mission_timeout_bounds_a_wait(self):
        start = time.monotonic()
        proc = self.run_mission("timeout: 2\nsteps:\n  - wait: 80000\n  - goal: {x: 0, y: 0}\n")
        self.assertEqual(proc.returncode, 1, proc.stderr[-300:])
        self.assertLess(time.monotonic() - start, 100)


if __name__ == "__main__":
    unittest.main()
