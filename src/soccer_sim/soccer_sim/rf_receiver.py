"""The robots' RF receivers, simulated: a TCP server that a pyserial `socket://` URL writes to.

No rclpy. Each connection is a 2400-baud line of its own (INTERFACES.md, RF link): a byte
that arrives at sim time t is on the air behind the bytes before it, one byte time each
(10 bits at 2400 baud), so a frame takes effect when its last byte would have arrived:

    server = RfServer('127.0.0.1', 7424)
    server.poll(now)                 # take what the sockets hold, stamped with sim time `now`
    for t, frame in server.due(t1):  # frames whose last byte is in by t1, in time order
        ...

Frames (the triples of thesis frames and of packets) are found with the shared
soccer_msgs_py.rf_protocol.StreamDecoder, so the simulator accepts exactly what the firmware
accepts. A line holds at most LINE_HOLD_S of air time: bytes beyond that are lost, as they are
when a UART's FIFO is full, so a flood cannot queue stale commands for minutes. Clients may
connect, drop and reconnect at any time; when a client drops, what it wrote that has not
started on the air by then is dropped with it.
"""
from __future__ import annotations

import contextlib
import select
import socket
from collections import deque
from dataclasses import dataclass

from soccer_msgs_py.rf_protocol import BYTE_TIME_S, Frame, StreamDecoder, packet_time

# Longest air time one line holds: four three-robot packets (200 ms, 48 bytes). More than the
# bridge's pacing ever leaves waiting (two packets of catch-up), while a real UART and radio
# hold only a few bytes: what arrives beyond this is lost.
LINE_HOLD_S = 4 * packet_time(3)


class VirtualLine:
    """One serial line: bytes queue behind each other at one byte time each."""

    def __init__(self, byte_time: float = BYTE_TIME_S, hold_s: float | None = LINE_HOLD_S) -> None:
        self.byte_time = byte_time
        # None: unbounded (tests that hand over long byte strings at once)
        self.hold_bytes = None if hold_s is None else max(1, round(hold_s / byte_time))
        self.decoder = StreamDecoder()
        self._queue: deque[tuple[float, int]] = deque()   # (time its stop bit ends, byte)
        self._free = float('-inf')                        # when the line is idle again
        self.bytes_in = 0
        self.bytes_dropped = 0
        self.frames_out = 0

    def push(self, data: bytes, now: float) -> None:
        """Bytes handed to the line at sim time `now` (they start as soon as the line is free;
        those that do not fit in what the line holds are lost)."""
        t = max(now, self._free)
        waiting = max(0, round((t - now) / self.byte_time))
        room = len(data) if self.hold_bytes is None else max(0, self.hold_bytes - waiting)
        for b in data[:room]:
            t += self.byte_time
            self._queue.append((t, b))
        self._free = t
        self.bytes_in += len(data)
        self.bytes_dropped += max(0, len(data) - room)

    def drop_unsent(self, now: float) -> int:
        """Forgets the bytes that have not started on the air by `now` (the writer is gone);
        returns how many."""
        q = self._queue
        n = 0
        while q and q[-1][0] - self.byte_time > now + 1e-12:
            q.pop()
            n += 1
        self._free = q[-1][0] if q else min(self._free, now)
        self.bytes_dropped += n
        return n

    def due(self, until: float) -> list[tuple[float, Frame]]:
        """Frames completed by `until`, each with the time its last byte arrived."""
        out = []
        q = self._queue
        while q and q[0][0] <= until + 1e-12:
            t, b = q.popleft()
            f = self.decoder.feed_byte(b)
            if f is not None:
                out.append((t, f))
        self.frames_out += len(out)
        return out

    @property
    def pending(self) -> int:
        return len(self._queue)

    @property
    def busy_until(self) -> float:
        return self._free


@dataclass
class _Client:
    sock: socket.socket | None
    peer: str
    line: VirtualLine


class RfServer:
    """Listens for RF byte streams; one VirtualLine per connection."""

    def __init__(self, host: str = '127.0.0.1', port: int = 7424,
                 byte_time: float = BYTE_TIME_S, hold_s: float | None = LINE_HOLD_S) -> None:
        self.byte_time = byte_time
        self.hold_s = hold_s
        self._listen = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        try:
            self._listen.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            self._listen.bind((host, port))
            self._listen.listen(8)
            self._listen.setblocking(False)
        except OSError:
            self._listen.close()
            raise
        self.host, self.port = self._listen.getsockname()[:2]
        self._clients: list[_Client] = []
        self.connections_total = 0
        self.bytes_total = 0       # read from the sockets
        self.frames_total = 0
        self._dropped_gone = 0     # bytes_dropped of lines already forgotten

    @property
    def connected(self) -> int:
        """How many clients are connected now."""
        return sum(1 for c in self._clients if c.sock is not None)

    def poll(self, now: float) -> int:
        """Accepts new clients and reads every socket without blocking; returns bytes read."""
        n = 0
        # One select() finds what is ready: cheaper than failing accept()/recv() calls.
        socks = [c.sock for c in self._clients if c.sock is not None]
        ready, _, _ = select.select([self._listen] + socks, [], [], 0.0)
        if self._listen in ready:
            while True:
                try:
                    sock, addr = self._listen.accept()
                except (BlockingIOError, InterruptedError):
                    break
                sock.setblocking(False)
                with contextlib.suppress(OSError):
                    sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
                client = _Client(sock, f'{addr[0]}:{addr[1]}',
                                 VirtualLine(self.byte_time, self.hold_s))
                self._clients.append(client)
                self.connections_total += 1
                ready.append(sock)   # it may have sent already
        for c in self._clients:
            while c.sock is not None and c.sock in ready:
                try:
                    data = c.sock.recv(65536)
                except (BlockingIOError, InterruptedError):
                    break
                except OSError:  # reset by peer
                    data = b''
                if not data:
                    c.sock.close()
                    c.sock = None
                    c.line.drop_unsent(now)
                    break
                c.line.push(data, now)
                n += len(data)
        self.bytes_total += n
        return n

    @property
    def bytes_dropped(self) -> int:
        """Bytes lost so far (beyond what a line holds, or unsent when their client dropped)."""
        return self._dropped_gone + sum(c.line.bytes_dropped for c in self._clients)

    def due(self, until: float) -> list[tuple[float, Frame]]:
        """Every line's frames completed by `until`, in time order; forgets drained closed lines."""
        out = []
        for c in self._clients:
            out.extend(c.line.due(until))
        keep = [c for c in self._clients if c.sock is not None or c.line.pending]
        self._dropped_gone += sum(c.line.bytes_dropped for c in self._clients if c not in keep)
        self._clients = keep
        out.sort(key=lambda tf: tf[0])
        self.frames_total += len(out)
        return out

    def close(self) -> None:
        for c in self._clients:
            if c.sock is not None:
                c.sock.close()
                c.sock = None
        self._clients = []
        self._listen.close()
