"""Scripted opponents for the simulator: the plug-in interface, the registry and the loader.

A policy drives the yellow team from inside the simulator, once per physics step, from the
true state of the world. It returns the target wheel speeds of each yellow robot; the
simulator's motor model (the same as for the blue robots) follows them.

    from soccer_sim.policies import OpponentPolicy, TeamView, register

    @register('my_team')
    class MyTeam(OpponentPolicy):
        def wheels(self, view: TeamView) -> list[tuple[float, float]]:
            return [self.drive_to(r, *view.ball, view) for r in view.own]

Names on the command line (`soccer-sim --ros-args -p opponent:=NAME`, `soccer-match
--opponent NAME`): a registered name, or `package.module:Class` for a class in any importable
module (registered or not). Installed packages can also offer policies through the entry-point
group `soccer_sim.opponents` (`name = package.module:Class`).
"""
from __future__ import annotations

import importlib
import math
from abc import ABC, abstractmethod
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from importlib.metadata import entry_points
from typing import ClassVar

import numpy as np

from soccer_msgs_py.geometry import FIELD, FieldGeometry, normalize_angle

ENTRY_POINT_GROUP = 'soccer_sim.opponents'


@dataclass(frozen=True)
class RobotView:
    """One robot as the simulator knows it (field frame, metres, radians, m/s, rad/s). The
    simulator gives `heading` as the body's angle, not wrapped to (-pi, pi] (wrap it with
    normalize_angle where that matters): the built-in policies compute with it as they did
    inside the simulator, so seeded matches repeat exactly."""
    x: float
    y: float
    heading: float
    vx: float = 0.0
    vy: float = 0.0
    omega: float = 0.0


@dataclass(frozen=True)
class TeamView:
    """What a policy sees on each step. `own` are the robots it drives (index = robot number),
    `others` the other team's. The yellow team attacks -x (`attack_sign` = -1)."""
    time: float
    own: tuple[RobotView, ...]
    others: tuple[RobotView, ...]
    ball: tuple[float, float]
    ball_velocity: tuple[float, float]
    field: FieldGeometry = FIELD
    attack_sign: float = -1.0

    @property
    def own_goal_x(self) -> float:
        return -self.attack_sign * self.field.half_length

    @property
    def their_goal_x(self) -> float:
        return self.attack_sign * self.field.half_length


@dataclass(frozen=True)
class PolicyContext:
    """What a policy is built with: its speed limit, the robots' size, the world's seeded
    generator (draw from it, never from a global one, so seeded matches repeat)."""
    top_speed: float          # m/s at power 10, the blue team's too
    max_speed: float          # this policy's limit: top_speed * the simulator's opponent_speed
    track: float              # wheel separation, m
    robot_radius: float
    ball_radius: float
    rng: np.random.Generator


class OpponentPolicy(ABC):
    """A scripted team. Subclasses implement `wheels`; `reset` is called at every kick-off."""
    name: ClassVar[str] = ''

    def __init__(self, ctx: PolicyContext) -> None:
        self.ctx = ctx

    def reset(self) -> None:  # noqa: B027 (optional hook: stateless policies need none)
        """Forget any state (a kick-off or the simulator's reset)."""

    @abstractmethod
    def wheels(self, view: TeamView) -> Sequence[tuple[float, float]]:
        """(left, right) target wheel speeds in m/s for each of `view.own`, in order."""

    # --- helpers for subclasses -----------------------------------------------------------
    def drive_to(self, r: RobotView, x: float, y: float, view: TeamView | None = None,
                 speed: float | None = None, face: float | None = None,
                 tol: float = 0.02) -> tuple[float, float]:
        """Wheel speeds that take robot `r` to (x, y): forwards or backwards, whichever end is
        nearer the target, turning on the spot when far off line; once there, turns to `face`
        (either end) if given."""
        vmax = self.ctx.max_speed if speed is None else speed
        dx, dy = x - r.x, y - r.y
        dist = math.hypot(dx, dy)
        if dist < tol:
            if face is None:
                return (0.0, 0.0)
            err = normalize_angle(face - r.heading)
            err = normalize_angle(err - math.pi) if abs(err) > math.pi / 2 else err
            w = max(-1.0, min(1.0, 4.0 * err)) * vmax
            return (-w / 2.0, w / 2.0)
        err = normalize_angle(math.atan2(dy, dx) - r.heading)
        sign = 1.0
        if abs(err) > math.pi / 2:      # the back is nearer: drive backwards
            err, sign = normalize_angle(err - math.pi), -1.0
        v = sign * vmax * max(0.0, math.cos(err)) * min(1.0, dist / 0.1 + 0.3)
        w = max(-1.0, min(1.0, 3.0 * err)) * vmax
        return (v - w / 2.0, v + w / 2.0)


_REGISTRY: dict[str, type[OpponentPolicy]] = {}


def register(name: str) -> Callable[[type[OpponentPolicy]], type[OpponentPolicy]]:
    """Class decorator: makes the policy known by `name`."""
    def add(cls: type[OpponentPolicy]) -> type[OpponentPolicy]:
        if name in _REGISTRY and _REGISTRY[name] is not cls:
            raise ValueError(f'opponent policy {name!r} is registered twice')
        cls.name = name
        _REGISTRY[name] = cls
        return cls
    return add


def policy_names() -> list[str]:
    """The registered names and those of installed entry points, sorted."""
    names = set(_REGISTRY)
    names.update(ep.name for ep in entry_points(group=ENTRY_POINT_GROUP))
    return sorted(names)


def load_policy(name: str) -> type[OpponentPolicy]:
    """The policy class for a registered name, an entry point, or `module:Class`."""
    if name in _REGISTRY:
        return _REGISTRY[name]
    for ep in entry_points(group=ENTRY_POINT_GROUP):
        if ep.name == name:
            return _checked(ep.load(), name)
    if ':' in name:
        module, _, attr = name.partition(':')
        try:
            obj = getattr(importlib.import_module(module), attr)
        except (ImportError, AttributeError) as e:
            raise ValueError(f'cannot load opponent policy {name!r}: {e}') from None
        return _checked(obj, name)
    raise ValueError(f'unknown opponent policy {name!r}; known: {", ".join(policy_names())}, '
                     'or module:Class')


def _checked(obj: object, name: str) -> type[OpponentPolicy]:
    if not (isinstance(obj, type) and issubclass(obj, OpponentPolicy)):
        raise ValueError(f'{name!r} is not an OpponentPolicy subclass')
    return obj


# The simulator's own policies and the panel register themselves on import (after everything
# above, which they use).
from . import builtin, panel  # noqa: E402, F401
