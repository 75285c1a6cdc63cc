"""The console in a real browser: Debian's headless Chromium, driven by Playwright, against a
short simulated match (the in-process lockstep runner, paced to real time at most), with
soccer-console as its own process. Saves the README's picture, docs/img/console.png, when
SOCCER_UPDATE_PICTURES=1 (otherwise a temporary copy, so a test run leaves the tree clean)."""
from __future__ import annotations

import math
import os
import shutil
import socket
import tempfile
import time

import pytest
from rosutil import ROOT, start_node, stop_node

CHROMIUM = '/usr/bin/chromium'
CHROMIUM_ARGS = ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic',
                 '--no-first-run', '--disable-background-networking',
                 '--disable-component-update', '--disable-sync']
PICTURE = ROOT / 'docs' / 'img' / 'console.png'
FRAME_S = 0.04

pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(not os.access(CHROMIUM, os.X_OK),
                       reason='no /usr/bin/chromium: tools/setup installs it only as root'),
]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


class Match:
    """The lockstep stack (idle opponents: nothing pushes a stopped robot) plus a probe on
    /soccer/stop; frames paced to real time at most, and
    none played while the simulator is paused (the runner owns time in lockstep)."""

    def __init__(self, domain: int) -> None:
        from rclpy.node import Node
        from std_msgs.msg import Bool

        from soccer_bringup.config import MatchConfig
        from soccer_bringup.lockstep import LockstepMatch
        from soccer_msgs_py import topics
        from soccer_msgs_py.qos import LATCHED, RELIABLE
        self.m = LockstepMatch(MatchConfig(duration=60.0, seed=2, opponent='idle',
                                         domain=domain, log_level='warn'))
        self.stops: list[bool] = []
        self.probe = Node('stop_probe', context=self.m.context)
        for q in (LATCHED, RELIABLE):
            self.probe.create_subscription(Bool, topics.STOP,
                                           lambda msg: self.stops.append(bool(msg.data)), q)
        self.m.executor.add_node(self.probe)
        self.truth: dict[int, list[tuple[float, float, float]]] = {}

    def play(self, frames: int = 1) -> None:
        for _ in range(frames):
            t0 = time.monotonic()
            if self.m.sim.paused:
                self.m.spin_for(FRAME_S)
                continue
            self.m.step()
            w = self.m.sim_world()
            self.truth[w.time_ns] = [(p.x, p.y, p.theta) for p in w.home_poses()]
            time.sleep(max(0.0, FRAME_S - (time.monotonic() - t0)))

    def play_until(self, cond, frames: int) -> bool:
        for _ in range(frames):
            if cond():
                return True
            self.play()
        return cond()

    def close(self) -> None:
        self.m.executor.remove_node(self.probe)
        self.probe.destroy_node()
        self.m.close()


@pytest.fixture
def console(ros_domain):
    pytest.importorskip('playwright')
    from playwright.sync_api import Error as PlaywrightError
    from playwright.sync_api import sync_playwright
    match = Match(ros_domain)
    port = _free_port()
    proc = start_node('soccer-console', ros_domain, '-p', f'port:={port}')
    profile = tempfile.mkdtemp(prefix='console-chromium-')
    try:
        with sync_playwright() as pw:
            browser = pw.chromium.launch_persistent_context(
                profile, executable_path=CHROMIUM, headless=True, args=CHROMIUM_ARGS,
                viewport={'width': 1400, 'height': 760})
            page = browser.new_page()
            errors: list[str] = []
            page.on('pageerror', lambda e: errors.append(str(e)))
            loaded = False
            for _ in range(100):    # the console process starting up
                match.play()
                try:
                    page.goto(f'http://127.0.0.1:{port}/', timeout=2000)
                    loaded = True
                    break
                except PlaywrightError:   # not listening yet
                    continue
            assert loaded, 'the console never served its page'
            yield match, page, errors
            browser.close()
    finally:
        rc, _out, err = stop_node(proc)
        match.close()
        shutil.rmtree(profile, ignore_errors=True)
    assert rc == 0, err[-2000:]


# consoleView.drawn, each home robot with the canvas's colours on a ring inside its cover.
DRAWN_WITH_PIXELS = """() => {
  const v = window.consoleView, c = document.getElementById('field').getContext('2d');
  const d = structuredClone(v.drawn), k = 0.5 * v.geometry.cover_radius * v.transform.scale;
  for (const r of d.home) {
    r.ring = [120, 150, 180, 210, 240].map((deg) => {
      const a = deg * Math.PI / 180;
      return Array.from(c.getImageData(Math.round(r.px + k * Math.cos(a)),
                                       Math.round(r.py + k * Math.sin(a)), 1, 1).data);
    });
  }
  return d;
}"""


def _drawn(page) -> dict | None:
    return page.evaluate('window.consoleView.drawn')


def _view(page, expr: str):
    return page.evaluate(f'window.consoleView.{expr}')


def test_page_draws_the_match_with_the_ground_truth_and_stop_stops_the_robots(console, tmp_path):
    match, page, errors = console
    # Discovery between the processes: until the page draws our three robots.
    assert match.play_until(lambda: len((_drawn(page) or {}).get('home', [])) == 3, 500)
    tr = _view(page, 'transform')
    samples, rings = [], []
    for _ in range(6):
        match.play(8)
        # What was drawn last and the canvas's pixels, read in one go (the page draws on).
        d = page.evaluate(DRAWN_WITH_PIXELS)
        samples.append(d)
        truth = match.truth[d['vision_stamp_ns']]   # what vision saw in that image
        for r in d['home']:
            tx, ty, _ = truth[r['id']]
            assert math.hypot(r['x'] - tx, r['y'] - ty) < 0.02    # vision's error, drawn
            # Drawn to scale where the field says ...
            assert r['px'] == pytest.approx(tr['ox'] + r['x'] * tr['scale'], abs=0.01)
            assert r['py'] == pytest.approx(tr['oy'] - r['y'] * tr['scale'], abs=0.01)
            # ... and the canvas has the robot's blue there: most of a ring inside its cover
            # on the side away from its labels (one point may lie under its heading line).
            rings.append((sum(c[2] > 180 and c[0] < 100 for c in r['ring']), r))
    # A robot touching the ball or an opponent may have them drawn over it: nearly all rings,
    # not every one, show its blue.
    blue = [r for n, r in rings if n >= 3]
    assert len(blue) >= len(rings) - len(rings) // 6, [r for n, r in rings if n < 3]
    # The robots drawn moved, as the ground truth did.
    first, last = samples[0], samples[-1]
    moved = [math.hypot(a['x'] - b['x'], a['y'] - b['y'])
             for a, b in zip(first['home'], last['home'])]
    t0, t1 = match.truth[first['vision_stamp_ns']], match.truth[last['vision_stamp_ns']]
    truth_moved = [math.hypot(a[0] - b[0], a[1] - b[1]) for a, b in zip(t0, t1)]
    assert max(moved) > 0.05
    for m, t in zip(moved, truth_moved):
        assert abs(m - t) < 0.03
    assert _view(page, 'images') > 0        # the camera image reached the page

    # STOP: the button publishes /soccer/stop true, the robots stop and stay stopped.
    page.click('#stop')
    assert match.play_until(lambda: True in match.stops, 100)
    assert match.play_until(match.m.robots_stopped, 25)
    match.play(12)     # the motors run down (motor_tau 0.1 s)
    held = list(match.truth[max(match.truth)])
    for _ in range(10):
        match.play()
        assert match.m.robots_stopped()
    now = match.truth[max(match.truth)]
    drift = [math.hypot(a[0] - b[0], a[1] - b[1]) for a, b in zip(held, now)]
    assert max(drift) < 0.005, drift
    assert match.play_until(lambda: page.inner_text('#stop') == 'RELEASE', 50)
    # The space bar releases it: false on /soccer/stop, and they play again.
    page.keyboard.press('Space')
    assert match.play_until(lambda: match.stops[-1] is False, 100)
    assert match.play_until(lambda: not match.m.robots_stopped(), 50)

    # The simulator's controls: pause, place the ball by clicking, resume.
    assert match.play_until(lambda: page.is_enabled('#pause'), 100)
    page.click('#pause')
    assert match.play_until(lambda: match.m.sim.paused, 100)
    page.check('#place')
    box = page.locator('#field').bounding_box()
    x, y = 0.3, 0.2
    page.mouse.click(box['x'] + (tr['ox'] + x * tr['scale']) * box['width'] / 880,
                     box['y'] + (tr['oy'] - y * tr['scale']) * box['height'] / 660)
    w = match.m.sim_world()
    assert match.play_until(lambda: math.dist(w.ball_position, (x, y)) < 0.01, 100)
    page.click('#pause')
    assert match.play_until(lambda: not match.m.sim.paused, 100)

    # The debug image and the potentials on demand, then the picture for the README.
    page.uncheck('#place')
    page.check('#s-debug')
    page.check('#s-potential')
    assert match.play_until(lambda: _view(page, 'potential') is not None, 200)
    assert match.play_until(lambda: _view(page, "imagesByKind['debug']"), 200)
    match.play(10)
    shot = PICTURE if os.environ.get('SOCCER_UPDATE_PICTURES') == '1' else tmp_path / 'console.png'
    shot.parent.mkdir(parents=True, exist_ok=True)
    page.screenshot(path=str(shot))
    assert shot.stat().st_size > 10_000
    assert errors == []
