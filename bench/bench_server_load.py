#!/usr/bin/python3
"""Control-loop period with and without WebSocket clients, and goal -> first motion latency.

Usage: bench/bench_server_load.py build/release/server/safenav [clients=50] [seconds=10]
                                  [--realtime] [--rate-hz 20]

Starts `safenav --port 0` on 127.0.0.1 (with --realtime: SCHED_FIFO control thread), then
  1. idle:   no client for `seconds`;
  2. loaded: `clients` sessions subscribed at --rate-hz for 1 s warm-up + `seconds`, all in one asyncio
     process (tests/server/ws_asyncio.py), so the generator really offers clients x rate;
and reads the loop's start-to-start period percentiles over the last 400 cycles (10 s at 40 Hz)
from /api/v1/health after each phase. Prints one JSON object: the periods, the frames each
client really received per second, the server's and this process's CPU time, the load average.
Finally a goal over WebSocket is timed to the first state frame with a non-zero command.
Load stays on loopback, bounded in count and time.
"""
import argparse
import asyncio
import json
import os
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests",
                                "server"))
from safenav_server import Server  # noqa: E402
from ws_asyncio import Session, state_seq  # noqa: E402

TICKS = os.sysconf("SC_CLK_TCK")
WARMUP_S = 1.0


def cpu_s(pid):
    """utime + stime of a process [s] (/proc/PID/stat fields 14 and 15)."""
    with open("/proc/%d/stat" % pid) as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / TICKS


def loop_figures(server):
    loop = server.http("GET", "/api/v1/health")[2]["loop"]
    return {k: loop[k] for k in ("period_ms", "period_ms_p50", "period_ms_p99", "period_ms_max",
                                 "overruns", "max_cycle_ms", "realtime")}


async def offer_load(port, clients, rate_hz, seconds):
    sessions = [await Session.connect("127.0.0.1", port) for _ in range(clients)]
    for s in sessions:
        s.send_text(json.dumps({"op": "subscribe", "rate_hz": rate_hz}))
    counts = [0] * clients
    spans = [[None, None] for _ in range(clients)]  # first and last state seq counted
    # Frames that piled up in the first sessions' sockets while the others connected are read
    # during a warm-up second and not counted: the count is what the server sends per second.
    start = time.monotonic() + WARMUP_S
    end = start + seconds

    async def read(i, s):
        while time.monotonic() < end:
            try:
                m = await asyncio.wait_for(s.recv(), 1.0)
            except asyncio.TimeoutError:
                continue
            if m is None:
                return
            seq = state_seq(m)
            if seq is not None and time.monotonic() >= start:
                counts[i] += 1
                spans[i][0] = seq if spans[i][0] is None else spans[i][0]
                spans[i][1] = seq

    await asyncio.gather(*[read(i, s) for i, s in enumerate(sessions)])
    return sessions, counts, spans


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("binary")
    ap.add_argument("clients", nargs="?", type=int, default=50)
    ap.add_argument("seconds", nargs="?", type=float, default=10.0)
    ap.add_argument("--realtime", action="store_true")
    ap.add_argument("--rate-hz", type=float, default=20.0)
    args = ap.parse_args()
    os.environ["SAFENAV_BIN"] = args.binary
    extra = ["--realtime"] if args.realtime else []
    server = Server(*extra)
    pid = server.proc.pid
    try:
        server.wait_roadmap()
        t0, c0 = time.monotonic(), cpu_s(pid)
        time.sleep(args.seconds)
        idle = loop_figures(server)
        idle["server_cpu_percent"] = 100 * (cpu_s(pid) - c0) / (time.monotonic() - t0)

        t0, c0, g0 = time.monotonic(), cpu_s(pid), time.process_time()
        sessions, counts, spans = asyncio.run(
            offer_load(server.port, args.clients, args.rate_hz, args.seconds))
        wall = time.monotonic() - t0
        loaded = loop_figures(server)
        loaded["server_cpu_percent"] = 100 * (cpu_s(pid) - c0) / wall
        loaded["generator_cpu_percent"] = 100 * (time.process_time() - g0) / wall
        per_client = sorted(n / args.seconds for n in counts)
        loaded["frames_per_client_hz"] = {"min": per_client[0],
                                          "median": per_client[len(per_client) // 2],
                                          "max": per_client[-1]}
        # The same in robot time: frames over the span of control cycles they came from. A
        # generator that falls behind still reads every frame, later: this rate is the server's.
        cycle_s = loaded["period_ms"] * 1e-3
        by_seq = sorted((n - 1) / ((b - a) * cycle_s) for n, (a, b) in zip(counts, spans)
                        if n > 1 and b > a)
        loaded["frames_per_client_hz_by_cycle"] = {"min": by_seq[0],
                                                   "median": by_seq[len(by_seq) // 2],
                                                   "max": by_seq[-1]}
        loaded["frames_total"] = sum(counts)
        for s in sessions:
            s.close()

        c = server.connect()
        c.request({"op": "subscribe", "rate_hz": 50})
        pose = c.latest_state()["pose"]
        t_goal = time.monotonic()
        c.send({"op": "goal", "pose": {"x": pose["x"] + 1.5, "y": pose["y"] + 0.5, "yaw": 0.0}})
        c.latest_state(timeout=10,
                       where=lambda s: s["command"]["v"] != 0 or s["command"]["omega"] != 0)
        latency_ms = (time.monotonic() - t_goal) * 1e3
        c.close()
        print(json.dumps({
            "clients": args.clients, "rate_hz": args.rate_hz, "seconds": args.seconds,
            "offered_frames_per_s": args.clients * args.rate_hz,
            "loadavg_1_5_15": list(os.getloadavg()),
            "idle": idle, "loaded": loaded,
            "p99_increase_ms": loaded["period_ms_p99"] - idle["period_ms_p99"],
            "goal_to_motion_ms": latency_ms}, indent=2))
    finally:
        server.stop()


if __name__ == "__main__":
    main()
