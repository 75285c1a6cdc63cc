"""Helpers for tests that run real nodes."""
from __future__ import annotations

import math
import os
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
BIN = Path(sys.executable).parent


def node_env(domain: int, **extra: str) -> dict:
    env = dict(os.environ)
    env['ROS_DOMAIN_ID'] = str(domain)
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    env['PYTHONUNBUFFERED'] = '1'
    env.update(extra)
    return env


def start_node(script: str, domain: int, *ros_args: str, **popen) -> subprocess.Popen:
    """Starts a console script (e.g. 'soccer-planner') on the given domain."""
    cmd = [str(BIN / script)]
    if ros_args:
        cmd += ['--ros-args', *ros_args]
    return subprocess.Popen(cmd, env=node_env(domain), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, **popen)


def stop_node(p: subprocess.Popen, sig: int = 2, timeout: float = 10.0) -> tuple[int, str, str]:
    if p.poll() is None:
        p.send_signal(sig)
    try:
        out, err = p.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        p.kill()
        out, err = p.communicate()
    return p.returncode, out, err


def spin_until(executor, cond: Callable[[], bool], timeout: float = 10.0,
               resend: Callable[[], object] | None = None, resend_every: float = 0.0,
               spin_s: float = 0.02) -> bool:
    """Spins until cond() or the timeout; calls resend() at most every `resend_every` seconds
    meanwhile (best-effort topics, discovery)."""
    end = time.monotonic() + timeout
    last = -math.inf
    while time.monotonic() < end:
        if cond():
            return True
        if resend is not None and time.monotonic() - last >= resend_every:
            resend()
            last = time.monotonic()
        executor.spin_once(timeout_sec=spin_s)
    return cond()
