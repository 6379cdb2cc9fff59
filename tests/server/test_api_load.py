"""200 concurrent WebSocket sessions plus HTTP polling against one real server (issue #6, Load).

Loopback only, bounded in count and time (about 25 s of load). Asserts behaviour, never timing:
  * every session completes the handshake and receives state frames, newest first, in order;
  * slow readers get coalesced state: what they read is always recent (no growing backlog);
  * sessions that never read are not queued for: the server's RSS (/proc/PID/status) stays
    bounded while they sit there;
  * during the load, /api/v1/health and /api/v1/state answer, and an emergency stop sent by one
    session is acknowledged and reaches every session's stream.
The control loop's period under this load is printed (the figures belong to the benchmark,
bench/bench_server_load.py, not to a test).
"""
import asyncio
import json
import os
import time
import unittest
import urllib.request

from safenav_server import ServerTestCase
from ws_asyncio import Session, state_seq

FAST, SLOW, STALLED = 170, 20, 10  # 200 sessions
LOAD_S = 20.0
ESTOP_AT_S = 12.0
SLOW_READ_EVERY_S = 0.1  # a slow reader takes < 10 messages/s of the 20/s it subscribed to
SLOW_RCVBUF = 4096        # [bytes] (the kernel doubles it) about one state frame with scan
CYCLE_HZ = 40.0           # the control loop's rate: state seq counts cycles
# A reader that got every frame queued for it would lag by (20 - 10) frames/s x 20 s = 200
# frames = 400 cycles by the end; coalescing keeps the lag at what the socket buffers hold.
MAX_SLOW_LAG_CYCLES = 2 * CYCLE_HZ
# Frames queued for 10 stalled sessions at 20 Hz x ~8 kB over 20 s would be ~32 MB.
MAX_RSS_GROWTH_KB = 16 * 1024


def asan_binary(path):
    with open(path, "rb") as f:
        return b"__asan_init" in f.read()


def rss_kb(pid):
    with open("/proc/%d/status" % pid) as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    raise AssertionError("no VmRSS for pid %d" % pid)


class TwoHundredSessions(ServerTestCase):
    def test_200_sessions_and_http_polling(self):
        r = asyncio.run(self.load())
        # Handshakes and state for everyone.
        self.assertEqual(len(r["fast"]) + len(r["slow"]) + r["stalled_connected"],
                         FAST + SLOW + STALLED)
        for name, seqs in [("fast", s) for s in r["fast"]] + [("slow", s) for s in r["slow"]]:
            self.assertGreaterEqual(len(seqs), 10, "a %s session got almost no state" % name)
            self.assertTrue(all(a < b for a, b in zip(seqs, seqs[1:])),
                            "a %s session got state out of order" % name)
        # Coalescing: a slow reader's frames are recent, not the head of a growing queue.
        lags = [lag for per_session in r["slow_lags"] for lag in per_session]
        self.assertGreater(len(lags), 0)
        self.assertLess(max(lags), MAX_SLOW_LAG_CYCLES,
                        "slow reader lag %d cycles: frames are queued, not coalesced" % max(lags))
        # Bounded memory while 10 sessions never read. Under AddressSanitizer RSS measures its
        # quarantine of freed blocks (up to 256 MB), not our queues: there LeakSanitizer and the
        # Release run of this test carry the check.
        growth = max(r["rss_kb"]) - r["rss_kb"][0]
        if not asan_binary(os.environ["SAFENAV_BIN"]):
            self.assertLess(growth, MAX_RSS_GROWTH_KB, "server RSS grew by %d kB" % growth)
        # HTTP kept answering, and the emergency stop went through.
        self.assertGreater(len(r["http"]), 20)
        self.assertEqual({status for status, _ in r["http"]}, {200}, r["http"][-5:])
        self.assertTrue(r["estop_ack"], "no ack for the emergency stop")
        self.assertTrue(r["estop_http"], "GET /api/v1/state does not show the stop")
        self.assertEqual(r["saw_estop"], FAST, "sessions whose stream never showed the stop")
        print("\nloop under load: %s" % json.dumps(r["loop"]), flush=True)
        print("rss kB: first %d max %d; slow lag max %d cycles; http polls %d"
              % (r["rss_kb"][0], max(r["rss_kb"]), max(lags), len(r["http"])), flush=True)

    def test_a_flooding_client_is_rate_limited_but_its_emergency_stop_is_not(self):
        # docs/security.md "Rate limits": 50 messages/s sustained, burst 100; estop bypasses.
        c = self.server.connect()
        self.addCleanup(c.close)
        for i in range(400):
            c.send({"op": "get_params", "id": "flood-%d" % i})
        limited = c.next_of("error", timeout=10, where=lambda m: m.get("code") == "rate_limited")
        self.assertIn("too many messages", limited["message"])
        ack = c.request({"op": "estop", "reason": "flood test"})
        self.assertEqual(ack["type"], "ack", ack)
        self.assertTrue(c.latest_state(where=lambda s: s["estop"]["engaged"])["estop"]["engaged"])
        time.sleep(2.5)  # the bucket refills; only then may the same client release
        self.assertEqual(c.request({"op": "release"})["type"], "ack")

    async def load(self):
        port, pid = self.server.port, self.server.proc.pid
        subscribe = json.dumps({"op": "subscribe", "rate_hz": 20})
        fast = [await Session.connect("127.0.0.1", port) for _ in range(FAST)]
        # Receive buffers held small and fixed: what sits in the kernel is then a few frames, and
        # any lag beyond that would be frames the server queued.
        slow = [await Session.connect("127.0.0.1", port, sock_rcvbuf=SLOW_RCVBUF)
                for _ in range(SLOW)]
        stalled = [await Session.connect("127.0.0.1", port, sock_rcvbuf=4096)
                   for _ in range(STALLED)]
        for s in fast + slow + stalled:
            s.send_text(subscribe)
        latest = [0]  # newest seq any fast session has seen
        end = time.monotonic() + LOAD_S
        estop_sent = asyncio.Event()
        result = {"fast": [[] for _ in fast], "slow": [[] for _ in slow],
                  "slow_lags": [[] for _ in slow], "saw_estop": 0, "estop_ack": False,
                  "estop_http": False, "stalled_connected": len(stalled), "http": [],
                  "rss_kb": []}

        async def read_fast(i, s):
            saw = False
            while time.monotonic() < end:
                try:
                    m = await asyncio.wait_for(s.recv(), 5)
                except asyncio.TimeoutError:
                    continue
                if m is None:
                    return
                seq = state_seq(m)
                if seq is not None:
                    result["fast"][i].append(seq)
                    latest[0] = max(latest[0], seq)
                    if estop_sent.is_set() and not saw and b'"engaged":true' in m:
                        saw = True
                        result["saw_estop"] += 1
                elif b'"type":"ack"' in m and b'"op":"estop"' in m:
                    result["estop_ack"] = True

        async def read_slow(i, s):
            while time.monotonic() < end:
                await asyncio.sleep(SLOW_READ_EVERY_S)
                m = await s.recv()
                if m is None:
                    return
                seq = state_seq(m)
                if seq is not None:
                    result["slow"][i].append(seq)
                    if time.monotonic() > end - LOAD_S / 2:
                        result["slow_lags"][i].append(latest[0] - seq)

        def get(path):
            with urllib.request.urlopen(self.server.base + path, timeout=10) as resp:
                return resp.status, json.loads(resp.read())

        async def poll_http():
            paths = ["/api/v1/health", "/api/v1/state"]
            k = 0
            while time.monotonic() < end:
                status, body = await asyncio.to_thread(get, paths[k % 2])
                result["http"].append((status, paths[k % 2]))
                if status == 200 and "loop" in body and "uptime_s" in body:
                    result["loop"] = body["loop"]
                k += 1
                await asyncio.sleep(0.1)

        async def sample_rss():
            await asyncio.sleep(2.0)  # after every session's first frames
            while time.monotonic() < end:
                result["rss_kb"].append(rss_kb(pid))
                await asyncio.sleep(0.5)

        async def emergency_stop():
            await asyncio.sleep(ESTOP_AT_S)
            estop_sent.set()
            fast[0].send_text(json.dumps({"op": "estop", "id": 1, "reason": "load test"}))
            await asyncio.sleep(2.0)
            status, state = await asyncio.to_thread(get, "/api/v1/state")
            result["estop_http"] = status == 200 and state["estop"]["engaged"]

        await asyncio.gather(*[read_fast(i, s) for i, s in enumerate(fast)],
                             *[read_slow(i, s) for i, s in enumerate(slow)],
                             poll_http(), sample_rss(), emergency_stop())
        release = await Session.connect("127.0.0.1", port)
        release.send_text(json.dumps({"op": "release", "id": 2}))
        await asyncio.sleep(0.2)
        for s in fast + slow + stalled + [release]:
            s.close()
        return result


if __name__ == "__main__":
    unittest.main()
