"""Access control wired into the running server: control lease, emergency stop rights, dead
holders stopping the robot, Origin and Content-Type checks, tokens and roles, the audit trail.

Written against docs/security.md and docs/api.md; token digests are computed here with hashlib
(an independent SHA-256), the audit trail is read back from the run-log files on disk.
"""
import json
import os
import time
import unittest

import websocket

from safenav_server import SUBPROTOCOL, ServerTestCase, log_records, wait_for, write_token_file


class LeaseOnLoopback(ServerTestCase):
    """No token file: every local session is the 'local' principal; the lease decides who drives."""

    def goal_near(self, c, dx, dy):
        pose = c.latest_state()["pose"]
        return {"x": pose["x"] + dx, "y": pose["y"] + dy, "yaw": 0.0}

    def setUp(self):
        # Leave the robot idle and nobody in control between tests.
        c = self.server.connect()
        c.request({"op": "release"})
        c.request({"op": "cancel"})
        c.request({"op": "lease_release"})
        c.close()
        probe = self.server.connect()
        wait_for(lambda: probe.latest_state()["control"]["holder"] is None, 10, "a free lease")
        probe.close()

    def test_hello_and_state_show_who_is_in_control(self):
        a = self.connect()
        self.assertIs(a.hello["auth_required"], False)
        self.assertIsNone(a.hello["control"]["holder"])
        ack = a.request({"op": "lease_acquire"})
        self.assertEqual(ack["type"], "ack", ack)
        s = a.latest_state(where=lambda s: s["control"]["holder"] is not None)
        self.assertEqual(s["control"]["holder"], "local")
        self.assertEqual(s["control"]["session"], a.hello["session"])
        b = self.connect()
        self.assertEqual(b.hello["control"]["session"], a.hello["session"])

    def test_motion_command_takes_the_free_lease_and_refuses_a_second_driver(self):
        a = self.connect()
        b = self.connect()
        ack = a.request({"op": "goal", "pose": self.goal_near(a, 0.5, 0.0)})
        self.assertEqual(ack["type"], "ack", ack)
        self.assertEqual(ack["result"]["control"], "acquired")
        err = b.request({"op": "goal", "pose": self.goal_near(b, -0.5, 0.0)})
        self.assertEqual(err["type"], "error", err)
        self.assertEqual(err["code"], "busy")
        self.assertIn("local holds", err["message"])
        # Anyone may stop; only the holder may release the emergency stop.
        self.assertEqual(b.request({"op": "estop", "reason": "bystander"})["type"], "ack")
        b.latest_state(where=lambda s: s["estop"]["engaged"])
        err = b.request({"op": "release"})
        self.assertEqual(err["type"], "error", err)
        self.assertIn("control", err["message"])
        self.assertTrue(b.latest_state()["estop"]["engaged"])
        self.assertEqual(a.request({"op": "release"})["type"], "ack")
        b.latest_state(where=lambda s: not s["estop"]["engaged"])

    def test_parameters_are_refused_while_someone_else_drives(self):
        a = self.connect()
        b = self.connect()
        self.assertEqual(a.request({"op": "lease_acquire"})["type"], "ack")
        err = b.request({"op": "set_params", "values": {"z_safe": 0.35}})
        self.assertEqual(err["type"], "error", err)
        self.assertEqual(err["code"], "busy")
        self.assertIn("in control", err["message"])

    def test_holder_disconnecting_pauses_the_robot(self):
        a = self.connect()
        watcher = self.connect()
        ack = a.request({"op": "goal", "pose": self.goal_near(a, 2.0, 0.0)})
        self.assertEqual(ack["type"], "ack", ack)
        watcher.latest_state(timeout=30, where=lambda s: s["nav"] == "driving")
        a.close()
        ev = watcher.next_of("event", timeout=10, where=lambda m: "control lease" in m["message"])
        self.assertIn("disconnected", ev["message"])
        s = watcher.latest_state(timeout=5, where=lambda s: s["nav"] == "paused")
        self.assertIsNone(s["control"]["holder"])
        # Pausing really stops the base.
        s = watcher.latest_state(timeout=5, where=lambda s: abs(s["command"]["v"]) < 1e-6)
        self.assertEqual(s["nav"], "paused")

    def test_silent_holder_loses_the_lease_and_the_robot_stops(self):
        # A raw client that never reads stops draining its stream: it is "gone".
        url = "ws://127.0.0.1:%d/ws" % self.server.port
        silent = websocket.create_connection(url, subprotocols=[SUBPROTOCOL], timeout=10)
        self.addCleanup(silent.close)
        hello = json.loads(silent.recv())
        watcher = self.connect()
        goal = self.goal_near(watcher, 2.0, 0.0)
        silent.send(json.dumps({"op": "goal", "pose": goal}))
        watcher.latest_state(timeout=30, where=lambda s: s["control"]["session"] == hello["session"])
        ev = watcher.next_of("event", timeout=15, where=lambda m: "control lease" in m["message"])
        self.assertIn("robot paused", ev["message"])
        watcher.latest_state(timeout=5, where=lambda s: s["control"]["holder"] is None)

    def test_a_holder_that_reads_its_stream_keeps_the_lease_beyond_the_timeout(self):
        a = self.connect()  # its reader thread drains the stream
        self.assertEqual(a.request({"op": "lease_acquire"})["type"], "ack")
        time.sleep(5.0)  # longer than the 3 s heartbeat timeout, without sending anything
        s = a.latest_state()
        self.assertEqual(s["control"]["session"], a.hello["session"])

    def test_handover_needs_the_other_session_to_accept(self):
        a = self.connect()
        b = self.connect()
        self.assertEqual(a.request({"op": "lease_acquire"})["type"], "ack")
        ack = a.request({"op": "lease_handover", "to": b.hello["session"]})
        self.assertEqual(ack["type"], "ack", ack)
        s = b.latest_state(where=lambda s: s["control"]["offer_to"] == b.hello["session"])
        self.assertEqual(s["control"]["session"], a.hello["session"])
        self.assertEqual(b.request({"op": "lease_accept"})["type"], "ack")
        b.latest_state(where=lambda s: s["control"]["session"] == b.hello["session"])
        err = a.request({"op": "lease_handover", "to": "s-nonexistent"})
        self.assertEqual(err["type"], "error")

    def test_a_request_is_shown_to_the_holder_and_a_handover_grants_it_at_once(self):
        a = self.connect()
        b = self.connect()
        c = self.connect()
        self.assertEqual(a.request({"op": "lease_acquire"})["type"], "ack")
        s = a.latest_state(where=lambda s: s["control"]["session"] == a.hello["session"])
        self.assertIn({"session": b.hello["session"], "name": "local"}, s["control"]["operators"])
        self.assertGreaterEqual(s["control"]["operators_total"], 3)
        self.assertGreater(s["control"]["expires_in"], 0)
        self.assertLessEqual(s["control"]["expires_in"], s["control"]["timeout_s"])
        ack = b.request({"op": "lease_request"})
        self.assertEqual(ack["type"], "ack", ack)
        s = a.latest_state(where=lambda s: s["control"]["request_from"] == b.hello["session"])
        self.assertEqual(s["control"]["request_name"], "local")
        self.assertGreater(s["control"]["request_expires_in"], 0)
        # One open request at a time; the holder cannot ask itself.
        err = c.request({"op": "lease_request"})
        self.assertEqual(err["code"], "busy", err)
        self.assertIn("already asked", err["message"])
        self.assertEqual(a.request({"op": "lease_request"})["code"], "not_allowed")
        # The request is b's consent: the handover completes without lease_accept.
        ack = a.request({"op": "lease_handover", "to": b.hello["session"]})
        self.assertEqual(ack["type"], "ack", ack)
        self.assertEqual(ack["result"]["control"]["session"], b.hello["session"])
        s = c.latest_state(where=lambda s: s["control"]["session"] == b.hello["session"])
        self.assertIsNone(s["control"]["request_from"])
        self.assertIsNone(s["control"]["offer_to"])
        # Without a request, a handover is still only an offer.
        ack = b.request({"op": "lease_handover", "to": c.hello["session"]})
        self.assertEqual(ack["result"]["control"]["session"], b.hello["session"])
        self.assertEqual(ack["result"]["control"]["offer_to"], c.hello["session"])

    def test_the_operator_list_in_every_frame_is_capped(self):
        clients = [self.connect() for _ in range(10)]
        s = clients[0].latest_state(where=lambda s: s["control"]["operators_total"] >= 10)
        self.assertEqual(len(s["control"]["operators"]), 8, s["control"])

    def test_holder_declines_a_request_and_a_requester_may_withdraw(self):
        a = self.connect()
        b = self.connect()
        self.assertEqual(a.request({"op": "lease_acquire"})["type"], "ack")
        self.assertEqual(b.request({"op": "lease_request"})["type"], "ack")
        ack = a.request({"op": "lease_decline"})
        self.assertEqual(ack["type"], "ack", ack)
        self.assertIn("keeps control", ack["result"]["message"])
        s = b.latest_state(where=lambda s: s["control"]["request_from"] is None)
        self.assertEqual(s["control"]["session"], a.hello["session"])
        self.assertEqual(b.request({"op": "lease_request"})["type"], "ack")
        ack = b.request({"op": "lease_decline"})
        self.assertIn("withdrew", ack["result"]["message"])
        # Nothing left to decline.
        self.assertEqual(b.request({"op": "lease_decline"})["code"], "not_allowed")
        # A request while the lease is free is refused: take it instead.
        self.assertEqual(a.request({"op": "lease_release"})["type"], "ack")
        err = b.request({"op": "lease_request"})
        self.assertEqual(err["code"], "not_allowed", err)
        self.assertIn("lease_acquire", err["message"])

    def test_lease_op_fields_are_validated(self):
        a = self.connect()
        for bad in ({"op": "lease_handover"}, {"op": "lease_handover", "to": 3},
                    {"op": "auth"}, {"op": "auth", "token": ""}, {"op": "lease_acquire", "x": 1},
                    {"op": "lease_request", "to": "s1"}):
            err = a.request(bad)
            self.assertEqual(err["type"], "error", bad)
            self.assertEqual(err["code"], "invalid_field", bad)

    def test_foreign_origin_is_refused_and_own_origin_accepted(self):
        with self.assertRaises(Exception):
            self.server.connect(origin="http://evil.example")
        own = self.server.connect(origin="http://127.0.0.1:%d" % self.server.port)
        self.assertEqual(own.hello["type"], "hello")
        own.close()

    def test_http_posts_need_json_content_type_and_a_free_lease(self):
        status, _, err = self.server.http("POST", "/api/v1/estop", raw=b'{"reason":"form"}',
                                          headers={"Content-Type": "text/plain"})
        self.assertEqual(status, 415)
        self.assertIn("application/json", err["error"]["message"])
        self.assertFalse(self.server.http("GET", "/api/v1/state")[2]["estop"]["engaged"])
        a = self.connect()
        self.assertEqual(a.request({"op": "lease_acquire"})["type"], "ack")
        pose = a.latest_state()["pose"]
        status, _, err = self.server.http("POST", "/api/v1/goal", body=pose)
        self.assertEqual(status, 409, err)
        self.assertEqual(err["error"]["code"], "busy")


class ControlRequestLifetime(ServerTestCase):
    """A request for control lapses after the offer timeout (1 s here) and dies with its session."""

    wait_for_roadmap = False

    @classmethod
    def server_arguments(cls, folder):
        path = os.path.join(folder, "safenav.yaml")
        with open(path, "w") as f:
            f.write("security:\n  lease: {offer_timeout_s: 1.0}\n")
        return ("--config", path)

    def test_a_lapsed_request_is_no_longer_consent(self):
        a = self.connect()
        b = self.connect()
        self.assertEqual(a.request({"op": "lease_acquire"})["type"], "ack")
        self.assertEqual(b.request({"op": "lease_request"})["type"], "ack")
        ev = a.next_of("event", timeout=10, where=lambda m: "lapsed" in m["message"])
        self.assertIn("request for control lapsed", ev["message"])
        a.latest_state(where=lambda s: s["control"]["request_from"] is None)
        # Without the request a hand-over is only an offer again.
        ack = a.request({"op": "lease_handover", "to": b.hello["session"]})
        self.assertEqual(ack["result"]["control"]["session"], a.hello["session"], ack)
        self.assertEqual(ack["result"]["control"]["offer_to"], b.hello["session"])
        self.assertEqual(a.request({"op": "lease_release"})["type"], "ack")

    def test_a_request_ends_with_the_requester(self):
        a = self.connect()
        b = self.server.connect()
        self.assertEqual(a.request({"op": "lease_acquire"})["type"], "ack")
        self.assertEqual(b.request({"op": "lease_request"})["type"], "ack")
        a.latest_state(where=lambda s: s["control"]["request_from"] == b.hello["session"])
        b.close()
        s = a.latest_state(where=lambda s: s["control"]["request_from"] is None)
        self.assertNotIn(b.hello["session"], [o["session"] for o in s["control"]["operators"]])
        self.assertEqual(a.request({"op": "lease_release"})["type"], "ack")


class TokensAndRoles(ServerTestCase):
    """With a token file: unauthenticated sessions may only stop; roles decide the rest."""

    wait_for_roadmap = False

    @classmethod
    def server_arguments(cls, folder):
        path, cls.tokens = write_token_file(
            folder, {"alice": ["operator", "tuner"], "wall": ["viewer"]})
        cls.log_dir = os.path.join(folder, "log")
        cls.recordings = os.path.join(folder, "recordings")
        return ("--tokens", path, "--log-dir", cls.log_dir, "--recordings", cls.recordings)

    def test_only_an_operator_records_and_only_into_the_recording_folder(self):
        stranger = self.connect()
        self.assertEqual(stranger.request({"op": "record_start"})["code"], "not_allowed")
        wall = self.connect()
        self.assertEqual(wall.request({"op": "auth", "token": self.tokens["wall"]})["type"], "ack")
        err = wall.request({"op": "record_start"})
        self.assertEqual(err["code"], "not_allowed", err)
        alice = self.connect()
        self.assertEqual(alice.request({"op": "auth", "token": self.tokens["alice"]})["type"], "ack")
        err = alice.request({"op": "record_start", "dir": "../escape"})
        self.assertEqual(err["code"], "invalid_field", err)
        self.assertFalse(os.path.exists(os.path.join(self.dir.name, "escape")))
        ack = alice.request({"op": "record_start", "dir": "run-1"})
        self.assertEqual(ack["type"], "ack", ack)
        name = ack["result"]["file"]
        self.assertRegex(name, r"^safenav-\d{8}-\d{6}(-\d+)?\.mcap$")
        self.assertEqual(os.path.dirname(ack["result"]["path"]), os.path.join(self.recordings, "run-1"))
        self.assertEqual(alice.request({"op": "record_start"})["code"], "busy")
        s = alice.latest_state(where=lambda s: s.get("recording", {}).get("active")
                               and s["recording"]["frames"] > 10)
        self.assertEqual(s["recording"]["file"], name)
        self.assertEqual(wall.request({"op": "record_stop"})["code"], "not_allowed")
        ack = alice.request({"op": "record_stop"})
        self.assertEqual(ack["type"], "ack", ack)
        self.assertEqual(ack["result"]["file"], name)
        self.assertGreater(ack["result"]["bytes"], 0)
        self.assertEqual(ack["result"]["dropped"], 0)
        self.assertTrue(os.path.isfile(os.path.join(self.recordings, "run-1", name)))
        self.assertEqual(alice.request({"op": "record_stop"})["code"], "invalid_field")

    def bearer(self, name):
        return {"Authorization": "Bearer " + self.tokens[name]}

    def test_unauthenticated_session_may_stop_but_not_drive(self):
        c = self.connect()
        self.assertIs(c.hello["auth_required"], True)
        # A stranger learns nothing about the site: no map, parameters or operator names.
        for key in ("map", "params_schema", "control"):
            self.assertNotIn(key, c.hello)
        err = c.request({"op": "goal", "pose": {"x": 0, "y": 0, "yaw": 0}})
        self.assertEqual(err["code"], "not_allowed", err)
        self.assertEqual(c.request({"op": "estop", "reason": "stranger"})["type"], "ack")
        err = c.request({"op": "auth", "token": "wrong"})
        self.assertEqual(err["code"], "not_allowed")
        ack = c.request({"op": "auth", "token": self.tokens["alice"]})
        self.assertEqual(ack["type"], "ack", ack)
        self.assertEqual(ack["result"]["name"], "alice")
        self.assertIn(c.hello["session"],
                      [o["session"] for o in ack["result"]["control"]["operators"]])
        self.assertEqual(c.request({"op": "release"})["type"], "ack")
        self.assertEqual(c.request({"op": "lease_release"})["type"], "ack")

    def test_a_stranger_receives_no_events(self):
        stranger = self.connect()
        alice = self.connect()
        self.assertEqual(alice.request({"op": "auth", "token": self.tokens["alice"]})["type"], "ack")
        self.assertEqual(alice.request({"op": "lease_acquire"})["type"], "ack")
        self.assertEqual(alice.request({"op": "lease_release"})["type"], "ack")
        # The events name alice: her own session gets them, the unauthenticated one must not.
        alice.next_of("event", timeout=5, where=lambda m: "alice" in m["message"])
        time.sleep(1.0)
        with stranger.lock:
            leaked = [m for m in stranger.messages if m.get("type") == "event"]
        self.assertEqual(leaked, [])

    def test_viewer_may_watch_but_not_drive_or_tune(self):
        c = self.connect()
        self.assertEqual(c.request({"op": "auth", "token": self.tokens["wall"]})["type"], "ack")
        self.assertEqual(c.request({"op": "get_params"})["type"], "ack")
        for cmd in ({"op": "goal", "pose": {"x": 0, "y": 0, "yaw": 0}},
                    {"op": "set_params", "values": {"z_safe": 0.4}}, {"op": "lease_acquire"}):
            err = c.request(cmd)
            self.assertEqual(err["code"], "not_allowed", (cmd, err))

    def test_http_needs_a_bearer_token(self):
        status, _, err = self.server.http("GET", "/api/v1/health")
        self.assertEqual(status, 403, err)
        self.assertIn("Bearer", err["error"]["message"])
        self.assertEqual(self.server.http("GET", "/api/v1/health", headers=self.bearer("wall"))[0],
                         200)
        status, _, err = self.server.http("POST", "/api/v1/params", body={"z_safe": 0.4},
                                          headers=self.bearer("wall"))
        self.assertEqual(status, 403, err)

    def test_audit_trail_records_who_what_and_why(self):
        c = self.connect()
        self.assertNotIn("params_schema", c.hello)  # watching needs a role
        auth = c.request({"op": "auth", "token": self.tokens["alice"]})
        old = next(p["value"] for p in auth["result"]["params_schema"] if p["name"] == "z_safe")
        ack = c.request({"op": "set_params", "values": {"z_safe": 0.45}})
        self.assertEqual(ack["type"], "ack", ack)
        c.request({"op": "set_params", "values": {"z_safe": -1.0}})
        c.request({"op": "set_params", "values": {"z_safe": old}})

        def audit_records():
            records = log_records(self.log_dir, "audit", "set_params")
            return records if len(records) >= 3 else None

        records = wait_for(audit_records, 5, "three set_params audit records")
        accepted = [r for r in records if r["accepted"] and r["new"] == {"z_safe": 0.45}]
        self.assertTrue(accepted, records)
        self.assertEqual(accepted[-1]["who"]["principal"], "alice")
        self.assertEqual(accepted[-1]["old"], {"z_safe": old})
        self.assertEqual(accepted[-1]["who"]["session"], c.hello["session"])
        refused = [r for r in records if not r["accepted"]]
        self.assertTrue(refused, records)
        self.assertIn("z_safe", refused[-1]["reason"])
        for r in records:
            self.assertNotIn(self.tokens["alice"], json.dumps(r))

    def test_audit_of_a_map_change_names_the_map_it_would_replace(self):
        c = self.connect()
        self.assertEqual(c.request({"op": "auth", "token": self.tokens["alice"]})["type"], "ack")
        c.request({"op": "load_map", "path": "no_such_map.yaml"})

        record = wait_for(lambda: log_records(self.log_dir, "audit", "load_map") or None, 5,
                          "a load_map audit record")[-1]
        self.assertEqual(record["who"]["principal"], "alice")
        self.assertTrue(record["old"]["map"].endswith(".yaml"), record)
        self.assertIn("no_such_map.yaml", json.dumps(record["new"]))


if __name__ == "__main__":
    unittest.main()
