"""The serial port behind the bridge: opens, writes without blocking, reopens after a failure.

No rclpy. A `/dev/tty*` device or any pyserial URL (`socket://host:port`, `loop://`). Opening
runs in a short-lived thread (a socket connect may take seconds), writes go through select()
so they never block, and a port that fails (peer gone, USB adapter pulled) is closed and
retried with exponential backoff. Time for the backoff comes from the caller's clock.
"""
from __future__ import annotations

import select
import threading
from collections.abc import Callable

import serial

# Retry delays: fast first, then at most `max_backoff` apart, so a port that comes back is
# in use again within max_backoff plus the time to open it.
MIN_BACKOFF_S = 0.1


class SerialLink:
    def __init__(self, port: str, baud: int, max_backoff: float = 0.25,
                 log: Callable[[str, str], None] | None = None,
                 opener: Callable[[str, int], serial.SerialBase] | None = None) -> None:
        self.port = port
        self.baud = baud
        self.max_backoff = max(MIN_BACKOFF_S, max_backoff)
        self._log = log or (lambda level, text: None)
        self._opener = opener or _open_port
        self._ser: serial.SerialBase | None = None
        self._pending = bytearray()     # accepted from the scheduler, not yet by the OS
        self._backoff = MIN_BACKOFF_S
        self._next_try = -float('inf')
        self._thread: threading.Thread | None = None
        self._result: tuple[serial.SerialBase | None, str | None] | None = None
        self._lock = threading.Lock()
        self._last_error: str | None = None
        self.opens = 0                  # successful opens
        self.failures = 0               # ports lost after being open
        self.bytes_written = 0
        self.just_connected = False     # set on a new connection, cleared by the caller

    @property
    def connected(self) -> bool:
        return self._ser is not None

    # --- opening -----------------------------------------------------------------------------
    def service(self, now: float) -> None:
        """Call often: starts an open attempt when due, takes its result, checks for loss."""
        if self._ser is None:
            self.collect(now)
            if self._ser is None and self._thread is None and now >= self._next_try:
                self._thread = threading.Thread(target=self._open_worker, daemon=True,
                                                name='rf-port-open')
                self._thread.start()
            return
        self._drain_input(now)

    def _open_worker(self) -> None:
        try:
            ser, err = self._opener(self.port, self.baud), None
        except Exception as e:  # serial.SerialException, OSError, ValueError ...
            ser, err = None, str(e).splitlines()[0] if str(e) else type(e).__name__
        with self._lock:
            self._result = (ser, err)

    def collect(self, now: float) -> None:
        """Takes the result of a finished open attempt, if any (never starts one)."""
        with self._lock:
            result, self._result = self._result, None
        if result is None:
            return
        self._thread = None
        ser, err = result
        if ser is None:
            if err != self._last_error:
                # One clear line per new reason; retries are quiet.
                self._log('warn', f'cannot open RF port {self.port}: {err} '
                                  f'(retrying every {self.max_backoff:g} s at most)')
                self._last_error = err
            self._next_try = now + self._backoff
            self._backoff = min(self._backoff * 2.0, self.max_backoff)
            return
        self._ser = ser
        self._pending.clear()
        self._backoff = MIN_BACKOFF_S
        self._last_error = None
        self.opens += 1
        self.just_connected = True
        self._log('info', f'RF port {self.port} open at {self.baud} baud')

    def _fail(self, now: float, why: str) -> None:
        self._log('warn', f'RF port {self.port} failed: {why}; reopening')
        self.failures += 1
        self._close()
        self._next_try = now + MIN_BACKOFF_S
        self._backoff = MIN_BACKOFF_S
        self._last_error = None

    def _close(self) -> None:
        ser, self._ser = self._ser, None
        self._pending.clear()
        if ser is not None:
            try:
                ser.close()
            except Exception:
                pass

    def close(self) -> None:
        self._close()

    # --- traffic -----------------------------------------------------------------------------
    def _drain_input(self, now: float) -> None:
        """Nothing comes back on the link; reading tells whether the peer has gone."""
        try:
            n = self._ser.in_waiting
            if n:
                self._ser.read(min(int(n), 4096))
        except Exception as e:  # socket disconnected, EIO from a pulled adapter
            self._fail(now, _why(e))

    def busy(self) -> bool:
        """Bytes still waiting for the OS (it is not taking them): do not add more."""
        return bool(self._pending)

    def write(self, data: bytes, now: float) -> None:
        if self._ser is None:
            return
        self._pending += data
        self.flush(now)

    def flush(self, now: float) -> None:
        if self._ser is None or not self._pending:
            return
        try:
            if not _writable(self._ser):
                return
            n = self._ser.write(bytes(self._pending))
            n = len(self._pending) if n is None else int(n)
            del self._pending[:n]
            self.bytes_written += n
        except Exception as e:
            self._fail(now, _why(e))


def _open_port(port: str, baud: int) -> serial.SerialBase:
    # write_timeout=0: non-blocking; timeout=0: reads return at once.
    ser = serial.serial_for_url(port, baudrate=baud, bytesize=8, parity='N', stopbits=1,
                                timeout=0, write_timeout=0)
    try:
        ser.fileno()
    except Exception:
        ser.write_timeout = None  # no descriptor to select() on (loop://): plain writes
    sock = getattr(ser, '_socket', None)
    if sock is not None:
        try:
            selfie = sock.getsockname() == sock.getpeername()
        except OSError:
            selfie = False
        if selfie:
            # Retrying a local port nobody listens on can connect a socket to itself (Linux
            # TCP simultaneous open when the source port equals the port): not a receiver.
            ser.close()
            raise serial.SerialException(f'nothing listens on {port}')
    return ser


def _writable(ser: serial.SerialBase) -> bool:
    """select() on the port's descriptor, so write() can never spin or block."""
    try:
        fd = ser.fileno()
    except Exception:
        return True  # handlers without a descriptor (loop://) never block
    _, w, _ = select.select([], [fd], [], 0)
    return bool(w)


def _why(e: BaseException) -> str:
    text = str(e).splitlines()[0] if str(e) else ''
    return text or type(e).__name__
