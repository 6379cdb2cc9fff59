"""TLS end to end (docs/security.md "TLS"): a self-signed certificate made here with the openssl
CLI, `safenav --tls-cert --tls-key`, then https:// and wss:// with the certificate verified
against that CA (hostname included), a client without the CA refused by its own verification,
and plain http:// and ws:// refused by the server.
"""
import json
import os
import shutil
import socket
import ssl
import subprocess
import tempfile
import unittest
import urllib.error
import urllib.request

import websocket

from safenav_server import Server, SUBPROTOCOL


def make_self_signed(directory):
    """cert.pem / key.pem for CN=localhost, valid for 127.0.0.1 and localhost (RFC 6125 SAN)."""
    cert, key = os.path.join(directory, "cert.pem"), os.path.join(directory, "key.pem")
    subprocess.run(
        ["openssl", "req", "-x509", "-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1",
         "-nodes", "-keyout", key, "-out", cert, "-days", "2", "-subj", "/CN=localhost",
         "-addext", "subjectAltName=IP:127.0.0.1,DNS:localhost"],
        check=True, capture_output=True)
    os.chmod(key, 0o600)
    return cert, key


@unittest.skipUnless(shutil.which("openssl"), "needs the openssl CLI (Debian package openssl)")
class TlsEndToEnd(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        cls.cert, key = make_self_signed(cls.tmp.name)
        cls.server = Server("--tls-cert", cls.cert, "--tls-key", key)
        cls.context = ssl.create_default_context(cafile=cls.cert)

    @classmethod
    def tearDownClass(cls):
        cls.server.stop()
        cls.tmp.cleanup()

    def test_server_announces_https(self):
        self.assertEqual(self.server.scheme, "https")

    def test_https_api_with_verified_certificate(self):
        url = "https://127.0.0.1:%d/api/v1/health" % self.server.port
        with urllib.request.urlopen(url, context=self.context, timeout=10) as r:
            self.assertEqual(r.status, 200)
            health = json.loads(r.read())
        self.assertIn(health["status"], ("ok", "degraded"))
        self.assertIn("loop", health)

    def test_https_refused_by_a_client_that_does_not_trust_the_certificate(self):
        url = "https://127.0.0.1:%d/api/v1/health" % self.server.port
        with self.assertRaises(urllib.error.URLError) as cm:
            urllib.request.urlopen(url, context=ssl.create_default_context(), timeout=10)
        self.assertIsInstance(cm.exception.reason, ssl.SSLCertVerificationError)

    def test_wss_session_gets_hello_ack_and_state(self):
        ws = websocket.create_connection(
            "wss://127.0.0.1:%d/ws" % self.server.port, subprotocols=[SUBPROTOCOL], timeout=10,
            # The page's own origin is https:// (an http:// origin is refused over TLS).
            origin="https://127.0.0.1:%d" % self.server.port,
            sslopt={"cert_reqs": ssl.CERT_REQUIRED, "ca_certs": self.cert})
        self.addCleanup(ws.close)
        self.assertEqual(json.loads(ws.recv())["type"], "hello")
        ws.send(json.dumps({"op": "subscribe", "id": 3, "rate_hz": 10}))
        seen = set()
        for _ in range(50):
            m = json.loads(ws.recv())
            seen.add(m["type"])
            if m["type"] == "ack":
                self.assertEqual(m["id"], 3)
            if {"ack", "state"} <= seen:
                break
        self.assertLessEqual({"ack", "state"}, seen)
        # The peer certificate really is ours.
        der = ws.sock.getpeercert(binary_form=True)
        with open(self.cert) as f:
            self.assertEqual(der, ssl.PEM_cert_to_DER_cert(f.read()))

    def test_plain_ws_is_refused(self):
        with self.assertRaises((websocket.WebSocketException, OSError)):
            ws = websocket.create_connection("ws://127.0.0.1:%d/ws" % self.server.port,
                                             subprotocols=[SUBPROTOCOL], timeout=10)
            ws.recv()  # in case the upgrade looked accepted: no hello may ever come
            ws.close()

    def test_plain_http_gets_no_api_answer(self):
        # Raw bytes so no client library can upgrade or retry: the server must not answer in
        # clear text (it expects a TLS ClientHello and drops the connection).
        with socket.create_connection(("127.0.0.1", self.server.port), timeout=10) as s:
            s.sendall(b"GET /api/v1/health HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n")
            data = b""
            try:
                while True:
                    chunk = s.recv(4096)
                    if not chunk:
                        break
                    data += chunk
            except (ConnectionResetError, socket.timeout):
                pass
        self.assertNotIn(b"HTTP/1.1 200", data)
        self.assertNotIn(b'"loop"', data)


if __name__ == "__main__":
    unittest.main()
