"""Top-down drawing of one moment of a match (no rclpy): field, robots, ball, paths, roles.

Drawn to scale from the shared geometry (FIELD, COVER, BALL) with the renderers' PAINT
colours, so a frame looks like the camera's view without perspective or distortion.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import cv2
import numpy as np

from soccer_msgs_py.colors import ID_PATTERN, PAINT, ColorId
from soccer_msgs_py.geometry import BALL, COVER, FIELD

HEADER_PX = 36          # band above the field for score and time
LEGEND_PX = 24          # band below it: which colour is whose
TRAIL_COLOUR = (255, 150, 60)                  # the ball's last second (not the ball's red)
GOAL_COLOURS = {'home': PAINT['blue'], 'opponent': PAINT['yellow']}
EVENT_SHOWN_S = 3.0     # a goal's mark stays this long
MARGIN_M = 0.06         # floor shown around the walls and goals
PATH_COLOURS = ((80, 200, 255), (255, 160, 60), (150, 255, 120))  # robots 0, 1, 2 (RGB)
_PATCH = {ColorId.YELLOW: PAINT['yellow'], ColorId.MAGENTA: PAINT['magenta']}


@dataclass
class MatchState:
    """What is known at one instant (None / empty = not known)."""
    time: float | None = None
    ball: tuple[float, float] | None = None
    home: list[tuple[float, float, float] | None] = field(default_factory=lambda: [None] * 3)
    opponents: list[tuple[float, float]] = field(default_factory=list)
    paths: dict[int, list[tuple[float, float]]] = field(default_factory=dict)
    roles: dict[int, str] = field(default_factory=dict)
    behaviours: dict[int, str] = field(default_factory=dict)
    commands: dict[int, tuple[int, int]] = field(default_factory=dict)   # (way, power)
    score: tuple[int, int] | None = None
    source: str = ''  # 'ground truth' or 'vision'
    trail: list[tuple[float, float]] = field(default_factory=list)      # oldest first
    goals: list[dict] = field(default_factory=list)   # {'team', 'time', 'at': (x, y) | None}


class TopDown:
    """Draws MatchState as an RGB image; `px_per_m` sets the size (even width/height)."""

    def __init__(self, px_per_m: float = 300.0) -> None:
        self.ppm = px_per_m
        self.x0 = FIELD.half_length + FIELD.goal_depth + MARGIN_M  # metres left of centre
        self.y0 = FIELD.half_width + MARGIN_M
        w = int(round(2 * self.x0 * px_per_m))
        h = int(round(2 * self.y0 * px_per_m)) + HEADER_PX + LEGEND_PX
        self.width, self.height = w + w % 2, h + h % 2  # even: video codecs want it
        self._background = self._draw_field()

    def to_px(self, x: float, y: float) -> tuple[int, int]:
        """Field metres -> pixel (column, row); +y is up the image."""
        return (int(round((x + self.x0) * self.ppm)),
                int(round((self.y0 - y) * self.ppm)) + HEADER_PX)

    def _r(self, metres: float, at_least: int = 1) -> int:
        return max(at_least, int(round(metres * self.ppm)))

    def _draw_field(self) -> np.ndarray:
        img = np.zeros((self.height, self.width, 3), np.uint8)
        img[:] = (25, 25, 25)
        hl, hw, gw, gd = FIELD.half_length, FIELD.half_width, FIELD.goal_width / 2, FIELD.goal_depth
        cv2.rectangle(img, self.to_px(-hl, hw), self.to_px(hl, -hw), PAINT['floor'], -1)
        cv2.rectangle(img, self.to_px(-hl - gd, gw), self.to_px(-hl, -gw), PAINT['goal_home'], -1)
        cv2.rectangle(img, self.to_px(hl, gw), self.to_px(hl + gd, -gw), PAINT['goal_opponent'], -1)
        wall = PAINT['wall']
        t = max(2, self._r(0.01))
        for a, b in (((-hl, hw), (hl, hw)), ((-hl, -hw), (hl, -hw)),
                     ((-hl, hw), (-hl, gw)), ((-hl, -gw), (-hl, -hw)),
                     ((hl, hw), (hl, gw)), ((hl, -gw), (hl, -hw))):
            cv2.line(img, self.to_px(*a), self.to_px(*b), wall, t)
        line = tuple(int(c * 0.6 + 60) for c in PAINT['floor'])
        cv2.line(img, self.to_px(0, hw), self.to_px(0, -hw), line, 1)
        cv2.circle(img, self.to_px(0, 0), self._r(0.2), line, 1)
        self._draw_legend(img)
        return img

    def _draw_legend(self, img: np.ndarray) -> None:
        y = self.height - 8
        x = 10
        items = ((PAINT['blue'], 'ours: id label role, behaviour [way,power]'),
                 (PAINT['yellow'], 'opponents'), (PAINT['red'], 'ball'),
                 (TRAIL_COLOUR, 'its last second'), (PATH_COLOURS[0], 'paths'))
        for colour, text in items:
            cv2.circle(img, (x + 5, y - 4), 5, colour, -1, cv2.LINE_AA)
            cv2.putText(img, text, (x + 14, y), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (220, 220, 220),
                        1, cv2.LINE_AA)
            x += 14 + cv2.getTextSize(text, cv2.FONT_HERSHEY_SIMPLEX, 0.4, 1)[0][0] + 16

    def _text(self, img: np.ndarray, text: str, org: tuple[int, int], scale: float = 0.45,
              colour=(255, 255, 255)) -> None:
        """Outlined text moved inside the field's part of the picture."""
        (w, h), _ = cv2.getTextSize(text, cv2.FONT_HERSHEY_SIMPLEX, scale, 1)
        x = max(2, min(self.width - w - 2, org[0]))
        y = max(HEADER_PX + h + 2, min(self.height - LEGEND_PX - 3, org[1]))
        cv2.putText(img, text, (x, y), cv2.FONT_HERSHEY_SIMPLEX, scale, (0, 0, 0), 3, cv2.LINE_AA)
        cv2.putText(img, text, (x, y), cv2.FONT_HERSHEY_SIMPLEX, scale, colour, 1, cv2.LINE_AA)

    def draw(self, s: MatchState) -> np.ndarray:
        img = self._background.copy()
        for k, (x, y) in enumerate(s.trail):
            r = max(1, self._r(BALL.diameter / 4) * (k + 1) // max(1, len(s.trail)))
            cv2.circle(img, self.to_px(x, y), r, TRAIL_COLOUR, -1, cv2.LINE_AA)
        for i, pts in sorted(s.paths.items()):
            if len(pts) >= 2:
                poly = np.array([self.to_px(x, y) for x, y in pts], np.int32)
                cv2.polylines(img, [poly], False, PATH_COLOURS[i % len(PATH_COLOURS)], 2,
                              cv2.LINE_AA)
        for x, y in s.opponents:
            c = self.to_px(x, y)
            cv2.circle(img, c, self._r(COVER.cover_diameter / 2), PAINT['cover'], -1, cv2.LINE_AA)
            cv2.circle(img, c, self._r(COVER.opponent_patch_diameter / 2), PAINT['yellow'], -1,
                       cv2.LINE_AA)
        for i, pose in enumerate(s.home):
            if pose is not None:
                self._draw_home(img, i, pose, s)
        if s.ball is not None:
            cv2.circle(img, self.to_px(*s.ball), self._r(BALL.diameter / 2, 3), PAINT['red'], -1,
                       cv2.LINE_AA)
        self._draw_goals(img, s)
        self._draw_header(img, s)
        return img

    def _draw_goals(self, img: np.ndarray, s: MatchState) -> None:
        """A goal's mark for a few seconds: a ring where the ball went in and a caption."""
        if s.time is None:
            return
        for g in s.goals:
            if not 0.0 <= s.time - g['time'] <= EVENT_SHOWN_S:
                continue
            colour = GOAL_COLOURS.get(g['team'], (255, 255, 255))
            if g.get('at') is not None:
                cv2.circle(img, self.to_px(*g['at']), self._r(0.08), colour, 3, cv2.LINE_AA)
            text = f"GOAL {g['team']} at {g['time']:.1f} s"
            (w, h), _ = cv2.getTextSize(text, cv2.FONT_HERSHEY_SIMPLEX, 0.6, 1)
            x, y = self.width // 2 - w // 2, HEADER_PX + 8
            cv2.rectangle(img, (x - 6, y), (x + w + 6, y + h + 10), colour, -1)
            cv2.putText(img, text, (x, y + h + 4), cv2.FONT_HERSHEY_SIMPLEX, 0.6,
                        (255, 255, 255), 1, cv2.LINE_AA)

    def _draw_home(self, img: np.ndarray, i: int, pose: tuple[float, float, float],
                   st: MatchState) -> None:
        x, y, th = pose
        c, s = math.cos(th), math.sin(th)
        centre = self.to_px(x, y)
        cv2.circle(img, centre, self._r(COVER.cover_diameter / 2), PAINT['cover'], -1, cv2.LINE_AA)
        cv2.circle(img, centre, self._r(COVER.centre_patch_diameter / 2), PAINT['blue'], -1,
                   cv2.LINE_AA)
        left, right = ID_PATTERN.get(i, (ColorId.YELLOW, ColorId.YELLOW))
        fronts = ((COVER.left_front, _PATCH[left]), (COVER.right_front, _PATCH[right]))
        for (px, py), colour in fronts:
            p = self.to_px(x + c * px - s * py, y + s * px + c * py)
            cv2.circle(img, p, self._r(COVER.front_patch_diameter / 2), colour, -1, cv2.LINE_AA)
        tip = self.to_px(x + c * COVER.cover_diameter * 0.8, y + s * COVER.cover_diameter * 0.8)
        cv2.line(img, centre, tip, (255, 255, 255), 2, cv2.LINE_AA)
        org = (centre[0] + self._r(0.05), centre[1] - self._r(0.05))
        self._text(img, f'{i} {st.roles.get(i, "")}'.strip(), org)
        cmd = st.commands.get(i)
        second = ' '.join(x for x in (st.behaviours.get(i, ''),
                                      f'[{cmd[0]},{cmd[1]}]' if cmd else '') if x)
        if second:
            self._text(img, second, (org[0], org[1] + 15), 0.4, (200, 220, 255))

    def _draw_header(self, img: np.ndarray, s: MatchState) -> None:
        score = '-:-' if s.score is None else f'{s.score[0]}:{s.score[1]}'
        t = '--' if s.time is None else f'{s.time:7.2f} s'
        text = f'home {score} opponent    t = {t}'
        cv2.putText(img, text, (10, HEADER_PX - 11), cv2.FONT_HERSHEY_SIMPLEX, 0.6,
                    (255, 255, 255), 1, cv2.LINE_AA)
        if s.source:
            cv2.putText(img, s.source, (self.width - 130, HEADER_PX - 11),
                        cv2.FONT_HERSHEY_SIMPLEX, 0.45, (170, 170, 170), 1, cv2.LINE_AA)
