"""The console's web server (aiohttp, no rclpy): the page, its files and one WebSocket.

It runs its own asyncio loop in a thread beside the node's executor. Per page frame
(`rate`) it asks the ConsoleState for the state and sends it as JSON text to every page;
camera and debug images go as binary messages (state.pack_binary: a JSON header, then the
JPEG) at `image_rate`, only to pages that show them. A page that cannot keep up loses frames
(only the newest of each kind waits for a page), it never holds the others or the stack back.

What a page sends (JSON text), and the Controls method it calls:
    {"op": "stop", "value": true|false}          -> set_stop
    {"op": "pause", "value": true|false}         -> set_pause     (the simulator)
    {"op": "reset"}                              -> reset         (kick-off, the simulator)
    {"op": "place_ball", "x": m, "y": m}         -> place_ball    (the simulator)
    {"op": "streams", "camera": b, "debug": b, "potential": b}  what this page shows
    {"op": "stats", ...}                         the page's own figures (fps, image delay)
GET /stats gives the server's and the pages' figures as JSON (benchmarks and tests).
"""
from __future__ import annotations

import asyncio
import contextlib
import json
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any, Protocol

from aiohttp import WSMsgType, web

from soccer_msgs_py import topics

from .state import IMAGE_TOPICS, ConsoleState, ImageThrottle, Stream, geometry_message, pack_binary


class Controls(Protocol):
    def set_stop(self, value: bool) -> None: ...
    def set_pause(self, value: bool) -> None: ...
    def reset(self) -> None: ...
    def place_ball(self, x: float, y: float) -> None: ...
    def streams_changed(self, wanted: set[Stream]) -> None: ...


def static_dir() -> Path:
    return Path(str(resources.files('soccer_console') / 'static'))


@dataclass
class _Page:
    """One connected page. What waits for it is the newest message of each kind (state,
    camera, debug, potential): a newer one replaces one not yet sent, so a slow page gets
    fewer frames, never late ones, and one kind cannot crowd out another."""
    ws: web.WebSocketResponse
    streams: set[Stream] = field(default_factory=lambda: {Stream.CAMERA})
    waiting: dict[str, str | bytes] = field(default_factory=dict)
    ready: asyncio.Event = field(default_factory=asyncio.Event)
    sent: int = 0
    dropped: int = 0
    stats: dict = field(default_factory=dict)

    def offer(self, kind: str, msg: str | bytes) -> None:
        if kind in self.waiting:
            self.dropped += 1
        self.waiting[kind] = msg
        self.ready.set()


class ConsoleServer:
    """Serves on host:port from a thread; `start()` returns once it listens (or raises
    OSError, e.g. the port is taken); `stop()` ends it."""

    def __init__(self, state: ConsoleState, controls: Controls, host: str = topics.CONSOLE_HOST,
                 port: int = topics.CONSOLE_PORT, rate: float = 25.0, image_rate: float = 10.0,
                 potential_rate: float = 5.0, clock: Callable[[], float] = time.time) -> None:
        self.state = state
        self.controls = controls
        self.host, self.port = host, port
        self.rate = rate
        self.clock = clock
        self.images = {s: ImageThrottle(image_rate) for s in IMAGE_TOPICS}
        self.potential_period = 1.0 / potential_rate
        self.pages: list[_Page] = []
        self.frames_sent = 0
        self.frame_seconds = 0.0     # time spent making frames and JPEGs
        self._loop: asyncio.AbstractEventLoop | None = None
        self._thread: threading.Thread | None = None
        self._runner: web.AppRunner | None = None
        self._stopping: asyncio.Event | None = None

    # --- lifetime ---------------------------------------------------------------------------
    def start(self) -> None:
        ready: dict[str, Any] = {}
        started = threading.Event()

        def run() -> None:
            loop = asyncio.new_event_loop()
            self._loop = loop
            asyncio.set_event_loop(loop)
            try:
                loop.run_until_complete(self._open())
            except OSError as e:   # the port: reported to start()'s caller
                ready['error'] = e
                started.set()
                loop.close()
                return
            started.set()
            try:
                loop.run_until_complete(self._serve())
            finally:
                loop.run_until_complete(self._close())
                loop.close()

        self._thread = threading.Thread(target=run, name='soccer-console-server', daemon=True)
        self._thread.start()
        started.wait()
        if 'error' in ready:
            raise ready['error']

    def stop(self) -> None:
        if self._loop is not None and self._stopping is not None and self._thread is not None:
            self._loop.call_soon_threadsafe(self._stopping.set)
            self._thread.join(timeout=5.0)

    @property
    def url(self) -> str:
        host = self.host if self.host not in ('0.0.0.0', '') else '127.0.0.1'
        return f'http://{host}:{self.port}/'

    async def _open(self) -> None:
        self._stopping = asyncio.Event()
        app = web.Application()
        app.router.add_get('/', self._index)
        app.router.add_get('/ws', self._websocket)
        app.router.add_get('/stats', self._stats)
        app.router.add_get('/favicon.ico', lambda _r: web.Response(status=204))
        app.router.add_static('/static/', static_dir())
        self._runner = web.AppRunner(app, access_log=None)
        await self._runner.setup()
        site = web.TCPSite(self._runner, self.host, self.port)
        await site.start()
        if self.port == 0:  # the port the OS chose
            self.port = site._server.sockets[0].getsockname()[1]

    async def _close(self) -> None:
        for p in list(self.pages):
            await p.ws.close()
        if self._runner is not None:
            await self._runner.cleanup()

    # --- the page rate --------------------------------------------------------------------
    async def _serve(self) -> None:
        period = 1.0 / self.rate
        next_t = time.monotonic()
        last_potential = 0.0
        while not self._stopping.is_set():
            next_t += period
            now_m = time.monotonic()
            if next_t < now_m:        # late (a busy machine): skip, do not burst
                next_t = now_m + period
            if self.pages:
                t0 = time.perf_counter()
                self._send_frame()
                if now_m - last_potential >= self.potential_period:
                    last_potential = now_m
                    self._send_potential()
                self.frame_seconds += time.perf_counter() - t0
            with contextlib.suppress(TimeoutError):   # the next frame is due
                await asyncio.wait_for(self._stopping.wait(), max(0.0, next_t - time.monotonic()))

    def _send_frame(self) -> None:
        now = self.clock()
        frame = self.state.frame(now)
        frame['pages'] = len(self.pages)
        text = json.dumps(frame, separators=(',', ':'), allow_nan=False)
        for p in self.pages:
            p.offer('state', text)
        self.frames_sent += 1
        for stream, throttle in self.images.items():
            if not any(stream in p.streams for p in self.pages):
                continue
            got = throttle.take(self.state.latest(IMAGE_TOPICS[stream]), now)
            if got is None:
                continue
            header, jpeg = got
            header['sent'] = self.clock()
            msg = pack_binary(stream.value, header, jpeg)
            for p in self.pages:
                if stream in p.streams:
                    p.offer(stream.value, msg)

    def _send_potential(self) -> None:
        if not any(Stream.POTENTIAL in p.streams for p in self.pages):
            return
        pot = self.state.potential()
        if pot is None:
            return
        text = json.dumps(pot, separators=(',', ':'))
        for p in self.pages:
            if Stream.POTENTIAL in p.streams:
                p.offer(Stream.POTENTIAL.value, text)

    # --- HTTP -----------------------------------------------------------------------------
    async def _index(self, _request: web.Request) -> web.StreamResponse:
        return web.FileResponse(static_dir() / 'index.html')

    async def _stats(self, _request: web.Request) -> web.Response:
        return web.json_response(self.stats())

    def stats(self) -> dict:
        return {'frames_sent': self.frames_sent, 'frame_seconds': self.frame_seconds,
                'pages': [{'sent': p.sent, 'dropped': p.dropped,
                           'streams': sorted(s.value for s in p.streams), **p.stats}
                          for p in self.pages]}

    async def _websocket(self, request: web.Request) -> web.WebSocketResponse:
        ws = web.WebSocketResponse(heartbeat=10.0, max_msg_size=1 << 16)
        await ws.prepare(request)
        page = _Page(ws)
        await ws.send_str(json.dumps(geometry_message()))
        self.pages.append(page)
        self._streams_changed()
        sender = asyncio.ensure_future(self._sender(page))
        try:
            async for msg in ws:
                if msg.type == WSMsgType.TEXT:
                    self._on_page_message(page, msg.data)
                elif msg.type == WSMsgType.ERROR:
                    break
        finally:
            sender.cancel()
            self.pages.remove(page)
            self._streams_changed()
        return ws

    async def _sender(self, page: _Page) -> None:
        try:
            while True:
                await page.ready.wait()
                page.ready.clear()
                while page.waiting:
                    msg = page.waiting.pop(next(iter(page.waiting)))
                    if isinstance(msg, bytes):
                        await page.ws.send_bytes(msg)
                    else:
                        await page.ws.send_str(msg)
                    page.sent += 1
        except (ConnectionError, RuntimeError):
            pass   # the page went away; its handler cleans up

    def _on_page_message(self, page: _Page, text: str) -> None:
        try:
            m = json.loads(text)
            op = m.get('op')
            if op == 'stop':
                self.controls.set_stop(bool(m['value']))
            elif op == 'pause':
                self.controls.set_pause(bool(m['value']))
            elif op == 'reset':
                self.controls.reset()
            elif op == 'place_ball':
                self.controls.place_ball(float(m['x']), float(m['y']))
            elif op == 'streams':
                page.streams = {s for s in Stream if m.get(s.value)}
                self._streams_changed()
            elif op == 'stats':
                page.stats = {k: v for k, v in m.items() if k != 'op'}
        except (ValueError, KeyError, TypeError, AttributeError):
            pass   # a malformed message from a page changes nothing

    def _streams_changed(self) -> None:
        wanted: set[Stream] = set()
        for p in self.pages:
            wanted |= p.streams
        self.controls.streams_changed(wanted)
