"""A restart loses no mission log and comes back stopped (issue #6, Data and Faults).

Runs a mission with --log-dir, SIGKILLs the server mid-mission (no shutdown code runs), then
reads the run log from disk as docs/safety.md "Run log" describes it: JSON lines, the mission
command in the audit trail, state sampled at 2 Hz up to at most ~1 s before the kill. Restarts
on the same directory: the robot is stopped with no goal and never moves on its own, the old
file is byte-for-byte intact, and the new run writes a new file.
"""
import datetime
import glob
import hashlib
import json
import os
import resource
import tempfile
import time
import unittest

from safenav_server import Server

LOSS_BOUND_S = 1.0    # docs/safety.md: a crash loses at most the last second
STATE_PERIOD_S = 0.5  # state samples in the run log at 2 Hz


def utc(stamp):
    return datetime.datetime.strptime(stamp, "%Y-%m-%dT%H:%M:%S.%fZ").replace(
        tzinfo=datetime.timezone.utc).timestamp()


def read_lines(path):
    with open(path, "rb") as f:
        data = f.read()
    records = [json.loads(line) for line in data.splitlines() if line.strip()]
    return data, records


class RestartAfterKill(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.addCleanup(self.tmp.cleanup)
        self.log_dir = os.path.join(self.tmp.name, "log")

    def start(self):
        server = Server("--log-dir", self.log_dir)
        self.addCleanup(server.stop)
        server.wait_roadmap()
        return server

    def test_killed_mid_mission_log_kept_and_restart_is_stopped(self):
        server = self.start()
        c = server.connect()
        pose = c.latest_state()["pose"]
        goals = [{"x": pose["x"] + dx, "y": pose["y"] + dy, "yaw": 0.0}
                 for dx, dy in ((2.0, 0.5), (2.0, -1.0), (0.0, 0.0))]
        ack = c.request({"op": "mission", "goals": goals})
        self.assertEqual(ack["type"], "ack", ack)
        c.latest_state(timeout=30, where=lambda s: s["nav"] == "driving")
        time.sleep(3.0)  # mid-mission: several state samples and flushes
        moving = c.latest_state()
        self.assertEqual(moving["nav"], "driving")
        c.close()
        kill_time = time.time()
        server.proc.kill()  # SIGKILL: no destructor, no final flush
        server.proc.wait()

        files = sorted(glob.glob(os.path.join(self.log_dir, "run-*.jsonl")))
        self.assertEqual(len(files), 1, files)
        data, records = read_lines(files[0])  # every line is JSON, or this raises
        self.assertTrue(data.endswith(b"\n"), "the last line was cut")
        self.assertEqual(records[0]["type"], "log_start")
        self.assertNotIn("log_end", [r["type"] for r in records], "the kill was not abrupt")
        seqs = [r["seq"] for r in records if "seq" in r]
        self.assertEqual(seqs, sorted(seqs))
        missions = [r for r in records if r["type"] == "audit" and r.get("op") == "mission"]
        self.assertEqual(len(missions), 1, "the mission command is missing from the log")
        self.assertTrue(missions[0]["accepted"])
        states = [r for r in records if r["type"] == "state"]
        self.assertTrue(any(s["nav"] == "driving" for s in states))
        self.assertTrue(any(abs(s["command"]["v"]) > 0 for s in states))
        self.assertEqual(states[-1]["mission"]["count"], 3)
        # Everything up to LOSS_BOUND_S before the kill is on disk: the newest sample is no
        # older than that bound plus one sample period.
        newest = utc(states[-1]["t"])
        self.assertGreaterEqual(newest, kill_time - LOSS_BOUND_S - STATE_PERIOD_S,
                                "newest state sample %.2f s before the kill" % (kill_time - newest))
        self.assertTrue(any(r["type"] == "event" for r in records), "no events logged")
        digest = hashlib.sha256(data).hexdigest()

        # Restart on the same log directory.
        server = self.start()
        c = server.connect()
        first = c.latest_state()
        self.assertIsNone(first["goal"])
        self.assertEqual(first["mission"]["count"], 0)
        self.assertIn(first["nav"], ("idle",))
        deadline = time.monotonic() + 3.0
        while time.monotonic() < deadline:  # and it stays stopped on its own
            s = c.latest_state()
            self.assertEqual((s["command"]["v"], s["command"]["omega"]), (0.0, 0.0), s["nav"])
            self.assertIsNone(s["goal"])
        c.close()
        server.stop()

        with open(files[0], "rb") as f:
            self.assertEqual(hashlib.sha256(f.read()).hexdigest(), digest, "old log changed")
        files_after = sorted(glob.glob(os.path.join(self.log_dir, "run-*.jsonl")))
        self.assertEqual(len(files_after), 2, files_after)
        self.assertIn("run-000002-", os.path.basename(files_after[1]))
        _, new_records = read_lines(files_after[1])
        self.assertEqual(new_records[0]["type"], "log_start")
        self.assertEqual(new_records[-1]["type"], "log_end")  # a clean stop (SIGTERM) this time
        self.assertFalse([r for r in new_records if r["type"] == "audit"
                          and r.get("op") in ("goal", "mission", "resume")])


class RunLogDiskFull(unittest.TestCase):
    def test_failed_log_writes_are_reported_and_the_server_keeps_running(self):
        # A file-size limit makes write(2) fail with EFBIG once the file reaches it (and would
        # raise SIGXFSZ, which must not kill the server): the stand-in for a full disk.
        tmp = tempfile.TemporaryDirectory()
        self.addCleanup(tmp.cleanup)
        limit = 6 * 1024  # [bytes] a few seconds of state samples (~1 kB/s)

        def limit_file_size():
            resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

        server = Server("--log-dir", os.path.join(tmp.name, "log"), preexec_fn=limit_file_size)
        self.addCleanup(server.stop)
        c = server.connect()
        self.addCleanup(c.close)
        ev = c.next_of("event", timeout=60, where=lambda m: "run log" in m["message"])
        self.assertEqual(ev["level"], "error")
        self.assertIn("write(s) failed", ev["message"])
        self.assertIsNone(server.proc.poll(), "the server died")
        status, _, health = server.http("GET", "/api/v1/health")
        self.assertEqual(status, 200)
        self.assertGreater(c.latest_state()["seq"], 0)
        files = glob.glob(os.path.join(tmp.name, "log", "run-*.jsonl"))
        self.assertEqual(len(files), 1)
        self.assertLessEqual(os.path.getsize(files[0]), limit)


if __name__ == "__main__":
    unittest.main()
