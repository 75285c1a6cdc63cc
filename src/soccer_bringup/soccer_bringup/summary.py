"""The summary of a match, the same type for both runners (processes and lockstep). No rclpy.

`MatchSummary.to_dict()` is the JSON summary of docs/match.md: score, goals, duration, frames,
dropped, compute_latency, record, ...; each runner adds its own keys in `extra`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from soccer_msgs_py.stats import percentile

from .config import MatchConfig
from .stats import result_of


@dataclass
class MatchSummary:
    cfg: MatchConfig
    mode: str                       # 'multi-process', 'hardware' or 'in-process'
    score: list[int]
    goals: list[dict]               # [{'team': 'home' | 'opponent', 'time': s}]
    duration: float                 # simulated seconds played
    frames: dict[str, int]
    dropped: dict[str, int]
    compute_latency: dict
    air_latency: dict
    wall_time: float
    real_time_factor: float | None
    record: str | None
    end: str
    domain: int | None
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def result(self) -> str:
        return result_of(self.score)

    def to_dict(self) -> dict[str, Any]:
        cfg = self.cfg
        return {
            'score': self.score, 'goals': self.goals, 'result': self.result,
            'duration': self.duration, 'requested_duration': cfg.duration, 'seed': cfg.seed,
            'opponent': cfg.opponent, 'resolution': f'{cfg.width}x{cfg.height}',
            'mode': self.mode, 'frames': self.frames, 'dropped': self.dropped,
            'compute_latency': self.compute_latency, 'air_latency': self.air_latency,
            'wall_time': self.wall_time, 'real_time_factor': self.real_time_factor,
            'record': self.record, 'end': self.end, 'domain': self.domain, **self.extra,
        }


def _window_values(rf_history: list[dict], key: str) -> list[float]:
    out = []
    for status in rf_history:
        v = status.get('rf_bridge', {}).get(key)
        try:
            f = float(v)
        except (TypeError, ValueError):
            continue
        if math.isfinite(f):
            out.append(f)
    return out


def air_latency(rf_history: list[dict], compute: dict | None = None) -> dict:
    """Air latency from the bridge's /rf/status windows (about one a second).

    The bridge measures command age: from a command's arrival to the first byte of its frame
    on the wire. Per window it gives a median and a p95; here the median over the windows of
    each, the worst window's p95, the link use and the longest refresh gap. With the compute
    latency (image to command) added, `image_to_air_*` estimates image to first byte.
    """
    ages50 = _window_values(rf_history, 'age_median_ms')
    ages95 = _window_values(rf_history, 'age_p95_ms')
    use = _window_values(rf_history, 'link_use')
    gaps = _window_values(rf_history, 'refresh_max_ms')
    if not (ages50 or use):
        return {}
    out: dict[str, Any] = {
        'command_age_p50_ms': percentile(ages50, 50),
        'command_age_p95_ms': percentile(ages95, 50),
        'command_age_worst_p95_ms': max(ages95) if ages95 else None,
        'link_use': percentile(use, 50),
        'refresh_max_ms': max(gaps) if gaps else None,
        'windows': len(rf_history),
    }
    if compute and compute.get('p50_ms') is not None and out['command_age_p50_ms'] is not None:
        out['image_to_air_p50_ms'] = compute['p50_ms'] + out['command_age_p50_ms']
        out['image_to_air_p95_ms'] = compute['p95_ms'] + (out['command_age_p95_ms'] or 0.0)
    return {k: (round(v, 3) if isinstance(v, float) else v) for k, v in out.items()}


def format_summary(s: dict) -> str:
    """The summary as the lines `soccer-match` prints at the end."""
    goals = ', '.join(f"{g['team']} {g['time']:.1f}s" for g in s.get('goals', [])) or 'none'
    cl, vl = s.get('compute_latency', {}), s.get('vision_latency', {})

    def lat(d: dict) -> str:
        if not d or d.get('p50_ms') is None:
            return 'n/a'
        return f"p50 {d['p50_ms']:.1f} ms, p95 {d['p95_ms']:.1f} ms ({d['samples']} frames)"
    lines = [
        f"score      {s['score'][0]}:{s['score'][1]}  ({s.get('result', '')}, "
        f"{s.get('opponent', '')} opponents, seed {s.get('seed')})",
        f"goals      {goals}",
        f"duration   {s['duration']:.1f} s simulated in {s.get('wall_time', 0):.1f} s wall"
        f" (x{s.get('real_time_factor') or 0:.2f})",
        'frames     ' + ', '.join(f'{k} {v}' for k, v in s.get('frames', {}).items()),
        'dropped    ' + ', '.join(f'{k} {v}' for k, v in s.get('dropped', {}).items()),
        f"compute    image -> strategy output: {lat(cl)}",
    ]
    if 'vision_latency' in s:
        lines.append(f"vision     image -> vision output:   {lat(vl)}")
    air = s.get('air_latency') or {}
    if air:
        lines.append('air        ' + ', '.join(f'{k} {v}' for k, v in air.items()))
    if s.get('cpu_cores') is not None:
        lines.append(f"cpu        {s['cpu_cores']:.2f} cores for the stack: "
                     + ', '.join(f'{k} {v:.1f}s' for k, v in s.get('cpu_seconds', {}).items()))
    lines.append(f"record     {s.get('record') or '(not recorded)'}")
    if s.get('restarts'):
        lines.append('restarts   ' + ', '.join(f'{k} {v}' for k, v in s['restarts'].items()))
    lines.append(f"end        {s.get('end', '')}")
    return '\n'.join(lines)
