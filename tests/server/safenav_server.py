"""Starts a real `safenav --port 0` for a test and talks to it over 127.0.0.1.

Shared by test_api_ws.py and test_api_http.py; written against docs/api.md only (no code is
shared with the server). Needs Debian's python3-websocket (scripts/debian-packages.txt).
"""
import glob
import hashlib
import json
import math
import os
import re
import secrets
import subprocess
import tempfile
import threading
import time
import unittest
import urllib.error
import urllib.request

import websocket  # python3-websocket

SUBPROTOCOL = "safenav.v1"


class Server:
    """A safenav process on an ephemeral port; stop() kills it."""

    def __init__(self, *extra_args, preexec_fn=None):
        binary = os.environ.get("SAFENAV_BIN")
        if not binary:
            raise RuntimeError("SAFENAV_BIN is not set (ctest sets it)")
        self.proc = subprocess.Popen(
            [binary, "--port", "0", "--log-level", "warn", *extra_args],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, preexec_fn=preexec_fn)
        self.port = None
        self.stderr_lines = []
        threading.Thread(target=self._drain_stderr, daemon=True).start()
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            line = self.proc.stdout.readline()
            if not line:
                break
            m = re.search(r"safenav: open (https?)://127\.0\.0\.1:(\d+)/", line)
            if m:
                self.scheme, self.port = m.group(1), int(m.group(2))
                break
        if self.port is None:
            self.stop()
            raise RuntimeError("safenav did not start: " + "".join(self.stderr_lines[-20:]))
        threading.Thread(target=self.proc.stdout.read, daemon=True).start()
        self.base = "%s://127.0.0.1:%d" % (self.scheme, self.port)

    def _drain_stderr(self):
        for line in self.proc.stderr:
            self.stderr_lines.append(line)

    def stop(self):
        stop_process(self.proc)

    # --- HTTP ---
    def http(self, method, path, body=None, raw=None, headers=None):
        """Returns (status, headers, parsed JSON or bytes)."""
        data = raw if raw is not None else (json.dumps(body).encode() if body is not None else None)
        req = urllib.request.Request(self.base + path, data=data, method=method,
                                     headers=headers or {})
        if method == "POST" and not any(k.lower() == "content-type" for k in (headers or {})):
            req.add_header("Content-Type", "application/json")
        try:
            with urllib.request.urlopen(req, timeout=10) as r:
                status, hdrs, payload = r.status, r.headers, r.read()
        except urllib.error.HTTPError as e:
            status, hdrs, payload = e.code, e.headers, e.read()
        if hdrs.get("Content-Type", "").startswith("application/json"):
            payload = json.loads(payload)
        return status, hdrs, payload

    def wait_roadmap(self, timeout=120):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            status, _, health = self.http("GET", "/api/v1/health")
            if status == 200 and health.get("roadmap_ready"):
                return
            time.sleep(0.2)
        raise AssertionError("roadmap not ready after %d s" % timeout)

    # --- WebSocket ---
    def connect(self, **kw):
        return Client(self.port, **kw)


class Client:
    """A WebSocket session; messages are read into typed queues by a background thread."""

    def __init__(self, port, subprotocol=SUBPROTOCOL, path="/ws", origin=None):
        protocols = [subprotocol] if subprotocol else None
        extra = {"origin": origin} if origin else {}
        self.ws = websocket.create_connection("ws://127.0.0.1:%d%s" % (port, path),
                                              subprotocols=protocols, timeout=10, **extra)
        self.lock = threading.Condition()
        self.messages = []
        self.states = []
        self.closed = False
        threading.Thread(target=self._reader, daemon=True).start()
        self.hello = self.next_of("hello")
        self._next_id = 100

    def _reader(self):
        try:
            while True:
                text = self.ws.recv()
                if not text:
                    break
                m = json.loads(text)
                with self.lock:
                    if m.get("type") == "state":
                        self.states.append(m)
                        self.states = self.states[-400:]
                    else:
                        self.messages.append(m)
                    self.lock.notify_all()
        except Exception:
            pass
        with self.lock:
            self.closed = True
            self.lock.notify_all()

    def send(self, message):
        self.ws.send(json.dumps(message) if not isinstance(message, str) else message)

    def next_of(self, mtype, timeout=10, where=lambda m: True):
        """Removes and returns the first non-state message of `mtype` matching `where`."""
        deadline = time.monotonic() + timeout
        with self.lock:
            while True:
                for i, m in enumerate(self.messages):
                    if m.get("type") == mtype and where(m):
                        return self.messages.pop(i)
                left = deadline - time.monotonic()
                if left <= 0 or self.closed:
                    raise AssertionError("no %s message within %g s; got %s"
                                         % (mtype, timeout, self.messages[-5:]))
                self.lock.wait(left)

    def request(self, message, timeout=10):
        """Sends with a fresh id; returns the ack or error carrying that id."""
        self._next_id += 1
        message = dict(message, id=self._next_id)
        self.send(message)
        deadline = time.monotonic() + timeout
        with self.lock:
            while True:
                for i, m in enumerate(self.messages):
                    if m.get("id") == self._next_id and m.get("type") in ("ack", "error"):
                        return self.messages.pop(i)
                left = deadline - time.monotonic()
                if left <= 0 or self.closed:
                    raise AssertionError("no reply to %s" % message)
                self.lock.wait(left)

    def latest_state(self, timeout=10, where=lambda s: True):
        """Waits for a state frame newer than the call that matches `where`."""
        deadline = time.monotonic() + timeout
        with self.lock:
            start = self.states[-1]["seq"] if self.states else -1
            while True:
                for s in self.states:
                    if s["seq"] > start and where(s):
                        return s
                left = deadline - time.monotonic()
                if left <= 0 or self.closed:
                    last = self.states[-1] if self.states else None
                    raise AssertionError("no matching state within %g s; last: nav=%s pose=%s"
                                         % (timeout, last and last["nav"], last and last["pose"]))
                self.lock.wait(left)

    def states_after(self, seq):
        with self.lock:
            return [s for s in self.states if s["seq"] > seq]

    def close(self):
        try:
            self.ws.close()
        except Exception:
            pass


class ServerTestCase(unittest.TestCase):
    """A test class sharing one `safenav` in simulation, with a scratch folder for its files.
    Subclasses override server_arguments() to configure it."""

    wait_for_roadmap = True

    @classmethod
    def server_arguments(cls, folder):
        """Command-line arguments for the server; `folder` is the class's scratch folder."""
        return ()

    @classmethod
    def setUpClass(cls):
        cls.dir = tempfile.TemporaryDirectory()
        cls.server = Server(*cls.server_arguments(cls.dir.name))
        if cls.wait_for_roadmap:
            cls.server.wait_roadmap()

    @classmethod
    def tearDownClass(cls):
        cls.server.stop()
        cls.dir.cleanup()

    def connect(self, **kw):
        """A client closed when the test ends."""
        c = self.server.connect(**kw)
        self.addCleanup(c.close)
        return c


def distance(a, b):
    return math.hypot(a["x"] - b["x"], a["y"] - b["y"])


def angle_diff(a, b):
    return abs(math.remainder(a - b, 2 * math.pi))


def stop_process(proc):
    """Terminates proc, killing it if it has not exited within 10 s."""
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def wait_for(predicate, timeout, what):
    """Polls predicate every 50 ms; returns its first truthy value, or fails naming `what`."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(0.05)
    raise AssertionError("timed out after %g s waiting for %s" % (timeout, what))


def write_token_file(folder, roles_by_name):
    """Writes a --tokens file (docs/security.md) giving each name its roles, with fresh random
    tokens stored as SHA-256 digests; returns (path, {name: token})."""
    tokens = {name: secrets.token_hex(16) for name in roles_by_name}
    lines = ["tokens:"]
    for name, roles in roles_by_name.items():
        digest = hashlib.sha256(tokens[name].encode()).hexdigest()
        lines.append("  - {name: %s, roles: [%s], token_sha256: %s}"
                     % (name, ", ".join(roles), digest))
    path = os.path.join(folder, "tokens.yaml")
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")
    return path, tokens


def log_records(log_dir, rtype, op=None):
    """The complete run-log records of type `rtype` (and operation `op`) in log_dir, in file order;
    a line still being written is skipped."""
    records = []
    for path in sorted(glob.glob(os.path.join(log_dir, "*.jsonl"))):
        with open(path) as f:
            for line in f:
                try:
                    r = json.loads(line)
                except ValueError:
                    continue
                if r.get("type") == rtype and (op is None or r.get("op") == op):
                    records.append(r)
    return records
