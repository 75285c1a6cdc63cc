"""Vision parameters: colour references, classification mode, selection tolerances.

Thesis defaults: Table 3.2 (reference colours and radii). Everything is a parameter of the
node (see docs/vision.md) and can be written by `soccer-vision-calibrate`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from soccer_msgs_py.colors import PAINT, REFERENCES

# Names of the classified colours, in ColorId order (1..5).
COLOR_NAMES: tuple[str, ...] = ('red', 'blue', 'yellow', 'magenta', 'cyan')

# Classification modes.
MODE_THESIS = 'thesis'   # Table 3.2 exactly: RGB distance of the raw pixel
MODE_CHROMA = 'chroma'   # the same rule on the pixel scaled to max channel 255 (light-invariant)
MODES = (MODE_THESIS, MODE_CHROMA)


def _table_refs() -> dict[str, tuple[int, int, int]]:
    return {COLOR_NAMES[r.color - 1]: r.rgb for r in REFERENCES}


def _table_radii() -> dict[str, float]:
    return {COLOR_NAMES[r.color - 1]: r.radius for r in REFERENCES}


@dataclass(frozen=True)
class VisionConfig:
    # 'chroma' (default): every pixel is first scaled so its largest channel is 255, then the
    # Table 3.2 distance rule is applied. A global light change multiplies all channels and
    # so changes nothing; anti-aliased patch edges on the black cover keep their colour.
    # 'thesis': Table 3.2 on the raw RGB values (fails under +-30 % light, thesis 3.3.3).
    mode: str = MODE_CHROMA
    # Reference colours and radii (Table 3.2 by default). In chroma mode they are compared
    # with the max-normalised pixel, so Table 3.2's fully saturated colours fit as they are.
    references: dict[str, tuple[int, int, int]] = field(default_factory=_table_refs)
    radii: dict[str, float] = field(default_factory=_table_radii)
    # Chroma mode gates (ours): a pixel is only classified when it is bright enough to carry
    # a colour (max channel) and saturated enough ((max - min) / max) not to be floor, wall or
    # cover. Floor (40, 70, 45) has saturation 0.43, the painted patches about 0.9.
    min_value: int = 45
    min_saturation: float = 0.45
    # ... and below floor_check_below only when it is nearer its reference than the floor's
    # colour (floor_rgb, max-normalised as the pixel). A cast (gains 0.85..1.15) takes this
    # floor's saturation up to 0.58 and dull paint's down to it (magenta under a green cast):
    # saturation alone cannot tell them apart there, their colours can.
    floor_check_below: float = 0.6
    floor_rgb: tuple[int, int, int] = PAINT['floor']
    # Colour of the robot cover (what the patches blend with at their edges) and of the
    # patches as seen by the camera: used for the sub-pixel weights (unmixing).
    cover_rgb: tuple[int, int, int] = PAINT['cover']
    patch_rgb: dict[str, tuple[int, int, int]] = field(default_factory=lambda: {
        n: PAINT[n] for n in COLOR_NAMES})
    # Blob acceptance: a blob is "like" an object when its area is within [lo, hi] times the
    # area the camera model expects for that object at that place (our tolerance; the thesis
    # picks the blob nearest 300 px / 150 px for its own camera, 3.2.3).
    area_lo: float = 0.35
    area_hi: float = 2.8
    # An opponent patch (35 mm) has 2.5 times the area of a front patch (22 mm): a yellow
    # blob is only an opponent from this fraction of the opponent patch's area up.
    opp_area_lo: float = 0.9
    # ... and with no other front-patch-like blob this close (a home robot whose blue patch
    # was missed still has two front patches 40 mm apart: not an opponent).
    companion_m: float = 0.05
    # Smallest blob considered at all (pixels): specks below this are noise.
    min_blob_area: int = 2
    # Search window around a blue patch for its front patches (thesis 3.3.2: h = 20 px for
    # its camera), in metres on the patch plane: front patches sit 0.031 m from the centre.
    window_m: float = 0.055
    # A yellow blob this close to a blue patch is not a lonely opponent.
    lonely_m: float = 0.060
    # Largest tolerated error of the front patch layout (metres) when matching a robot.
    layout_tol_m: float = 0.014
    # A robot's patch lies on its black cover: the median brightness (max channel) of a ring
    # on the cover around a centre or opponent patch must be at most this fraction of the
    # patch's own. Rejects fragments of large coloured areas (goals, clothes) of patch size.
    ring_ratio: float = 0.45
    # Only the ball's colour counts beyond the field's lines (floor level): the goals are
    # painted in team colours, and a robot's patch next to one would join it.
    mask_outside_field: bool = True
    # 8-connectivity (as cv2's default) or 4.
    connectivity: int = 8
    # Sub-pixel refinement of blob centroids by colour unmixing (False: binary centroids,
    # as the thesis).
    subpixel: bool = True
    # Extra blur margin of the refinement window (pixels).
    refine_margin_px: float = 1.6

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise ValueError(f'mode must be one of {MODES}, got {self.mode!r}')
        if not 0.0 <= self.floor_check_below <= 1.0:
            raise ValueError(f'floor_check_below must be 0..1, got {self.floor_check_below}')
        if self.connectivity not in (4, 8):
            raise ValueError(f'connectivity must be 4 or 8, got {self.connectivity}')
        for n in COLOR_NAMES:
            if n not in self.references or n not in self.radii:
                raise ValueError(f'colour {n!r} needs a reference and a radius')
            if self.radii[n] <= 0:
                raise ValueError(f'radius of {n} must be positive')
            if len(self.references[n]) != 3 or not all(0 <= v <= 255 for v in self.references[n]):
                raise ValueError(f'reference of {n} must be 3 values 0..255')
        # A negative window or an empty area range would see nothing, without a word.
        for name in ('window_m', 'lonely_m', 'companion_m', 'layout_tol_m', 'area_lo',
                     'opp_area_lo', 'ring_ratio'):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f'{name} must be positive, got {v}')
        if not (math.isfinite(self.area_hi) and self.area_hi > self.area_lo):
            raise ValueError(f'area_hi must be above area_lo, got {self.area_lo}..{self.area_hi}')
        if self.min_blob_area < 1:
            raise ValueError(f'min_blob_area must be >= 1 pixel, got {self.min_blob_area}')
        if not 0 <= self.min_value <= 255:
            raise ValueError(f'min_value must be 0..255, got {self.min_value}')
        if not 0.0 <= self.min_saturation <= 1.0:
            raise ValueError(f'min_saturation must be 0..1, got {self.min_saturation}')
        if not (math.isfinite(self.refine_margin_px) and self.refine_margin_px >= 0):
            raise ValueError(f'refine_margin_px must be >= 0, got {self.refine_margin_px}')
