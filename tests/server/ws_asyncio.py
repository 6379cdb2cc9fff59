"""A small asyncio WebSocket client (RFC 6455) for load tests: hundreds of sessions in one
thread, one process, so the load generator does not starve on a 2-core machine.

Written from RFC 6455 alone (no code shared with the server or with websocket-client):
section 4.1 (opening handshake, Sec-WebSocket-Accept check), 5.2 (framing), 5.3 (client
masking), 5.5 (ping answered with a pong carrying the same payload).
"""
import asyncio
import base64
import hashlib
import os
import re
import struct

GUID = b"258EAFA5-E914-47DA-95CA-C5AB0DC85B11"  # RFC 6455 section 1.3
OP_CONT, OP_TEXT, OP_BINARY, OP_CLOSE, OP_PING, OP_PONG = 0x0, 0x1, 0x2, 0x8, 0x9, 0xA
# The top-level seq (keys are sorted: the scan's own "seq" comes earlier and ends with '}').
SEQ = re.compile(rb'"seq":(\d+),"t":')


class HandshakeError(Exception):
    pass


class Session:
    """One WebSocket session over an asyncio stream."""

    def __init__(self, reader, writer):
        self.reader = reader
        self.writer = writer
        self.pings = 0

    @classmethod
    async def connect(cls, host, port, path="/ws", subprotocol="safenav.v1", ssl=None,
                      server_hostname=None, sock_rcvbuf=None):
        if sock_rcvbuf is not None:
            import socket
            sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
            # Before connect: a small receive buffer makes a non-reading client choke quickly.
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, sock_rcvbuf)
            sock.setblocking(False)
            await asyncio.get_running_loop().sock_connect(sock, (host, port))
            # And a small stream buffer: asyncio otherwise reads ahead up to 128 kB.
            reader, writer = await asyncio.open_connection(sock=sock, ssl=ssl,
                                                           server_hostname=server_hostname,
                                                           limit=sock_rcvbuf)
        else:
            reader, writer = await asyncio.open_connection(host, port, ssl=ssl,
                                                           server_hostname=server_hostname)
        key = base64.b64encode(os.urandom(16))
        request = ("GET %s HTTP/1.1\r\nHost: %s:%d\r\nUpgrade: websocket\r\n"
                   "Connection: Upgrade\r\nSec-WebSocket-Key: %s\r\n"
                   "Sec-WebSocket-Version: 13\r\nSec-WebSocket-Protocol: %s\r\n\r\n"
                   % (path, host, port, key.decode(), subprotocol))
        writer.write(request.encode())
        head = await reader.readuntil(b"\r\n\r\n")
        lines = head.decode("latin-1").split("\r\n")
        if not lines[0].startswith("HTTP/1.1 101"):
            writer.close()
            raise HandshakeError(lines[0])
        headers = {}
        for line in lines[1:]:
            if ":" in line:
                name, value = line.split(":", 1)
                headers[name.strip().lower()] = value.strip()
        expected = base64.b64encode(hashlib.sha1(key + GUID).digest()).decode()
        if headers.get("sec-websocket-accept") != expected:
            writer.close()
            raise HandshakeError("bad Sec-WebSocket-Accept")
        if headers.get("sec-websocket-protocol") != subprotocol:
            writer.close()
            raise HandshakeError("subprotocol not accepted")
        return cls(reader, writer)

    def _send(self, opcode, payload):
        mask = os.urandom(4)
        n = len(payload)
        if n < 126:
            header = struct.pack("!BB", 0x80 | opcode, 0x80 | n)
        elif n < 65536:
            header = struct.pack("!BBH", 0x80 | opcode, 0x80 | 126, n)
        else:
            header = struct.pack("!BBQ", 0x80 | opcode, 0x80 | 127, n)
        masked = bytes(b ^ mask[i % 4] for i, b in enumerate(payload))
        self.writer.write(header + mask + masked)

    def send_text(self, text):
        self._send(OP_TEXT, text.encode())

    async def recv(self):
        """The next data message as bytes; answers pings on the way; None when closed."""
        message = b""
        while True:
            try:
                b0, b1 = await self.reader.readexactly(2)
                n = b1 & 0x7F
                if n == 126:
                    n = struct.unpack("!H", await self.reader.readexactly(2))[0]
                elif n == 127:
                    n = struct.unpack("!Q", await self.reader.readexactly(8))[0]
                if b1 & 0x80:
                    raise ValueError("server frames must not be masked (RFC 6455 5.1)")
                payload = await self.reader.readexactly(n) if n else b""
            except (asyncio.IncompleteReadError, ConnectionError):
                return None
            opcode = b0 & 0x0F
            if opcode == OP_PING:
                self.pings += 1
                self._send(OP_PONG, payload)
                continue
            if opcode == OP_CLOSE:
                return None
            if opcode == OP_PONG:
                continue
            message += payload
            if b0 & 0x80:  # FIN
                return message

    def close(self):
        try:
            self._send(OP_CLOSE, struct.pack("!H", 1000))
            self.writer.close()
        except Exception:
            pass


def state_seq(message):
    """The `seq` of a state message (without parsing the whole JSON), else None."""
    if b'"type":"state"' not in message:
        return None
    m = SEQ.search(message)
    return int(m.group(1)) if m else None
