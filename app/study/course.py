"""The obstacle course of the thesis' studies (Fig. 5.2): an L between two posts.

From the start point the payload goes a trolley-direction leg L_y (one value for a whole
study) and then the bridge-direction leg L_x (the trial's distance). Halfway along the
bridge leg two posts stand SD_obs = 3.5 m apart, centred on the bridge leg's line: the
payload (2.4 m across) passes between them with 0.55 m to spare on each side when it is
on the line and not swinging. The target is a rectangle at the end of the L that holds
both laser marks with a little room. A move that skips the trolley leg, or swings
sideways, strikes a post. Courses are data (JSON) and every part can move.

L_y is chosen as the thesis did: where the study crane's unshaped trolley residual is
largest (`trolley_leg`, over LEG_Y_RANGE on the model's residual curve).
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field, replace
from functools import lru_cache
from pathlib import Path

import numpy as np

LEG_Y_RANGE = (1.0, 2.5)  # m: long enough to matter, short enough for the trolley travel


@dataclass(frozen=True)
class Box:
    """Axis-aligned obstacle, m."""

    x0: float
    x1: float
    y0: float
    y1: float
    z0: float = 0.0
    z1: float = 2.0

    def __post_init__(self) -> None:
        if not (self.x0 < self.x1 and self.y0 < self.y1 and self.z0 < self.z1):
            raise ValueError("obstacle: need x0 < x1, y0 < y1, z0 < z1")


@dataclass(frozen=True)
class Course:
    name: str = "thesis"
    start_x: float = 2.0  # bridge position at the start, m
    start_y: float = 3.0  # trolley midpoint at the start, m
    leg_y: float | None = None  # trolley leg L_y, m; None: where the trolley residual peaks
    obstacle_gap: float = 3.5  # SD_obs: clear distance between the two posts, m
    obstacle_size: float = 0.3  # posts are square, m
    obstacle_height: float = 2.0
    posts_at: float = 0.5  # where the posts stand along the bridge leg (its fraction)
    target_length: float = 0.3  # along x, m: tighter than the residual sway of an unshaped move
    target_width: float = 2.8  # along y, m: the marks are 2.4 m apart
    settle_s: float = 2.0  # both marks inside this long ends the trial
    obstacles: tuple = field(default=())  # extra obstacles (Box), beyond the two posts

    def __post_init__(self) -> None:
        for name in ("obstacle_gap", "obstacle_size", "target_length", "target_width", "settle_s"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name}: must be positive")
        if self.leg_y is not None and not 0 <= self.leg_y <= 8:
            raise ValueError("leg_y: must be within 0-8 m")
        if not 0 < self.posts_at < 1:
            raise ValueError("posts_at: a fraction of the bridge leg, within (0, 1)")

    @property
    def end_y(self) -> float:
        if self.leg_y is None:
            raise ValueError("leg_y: unresolved; call Course.resolved(config) first")
        return self.start_y + self.leg_y

    def resolved(self, c) -> Course:
        """This course with L_y chosen on crane c when it was left to the model."""
        return self if self.leg_y is not None else replace(self, leg_y=trolley_leg(c))

    def posts(self, distance: float) -> list[Box]:
        """The two posts on the bridge leg of a move of `distance` m, across the path."""
        xc = self.start_x + self.posts_at * distance
        s, g, yc = self.obstacle_size, self.obstacle_gap, self.end_y
        y_lo, y_hi = yc - g / 2, yc + g / 2
        return [
            Box(xc - s / 2, xc + s / 2, y_lo - s, y_lo, 0.0, self.obstacle_height),
            Box(xc - s / 2, xc + s / 2, y_hi, y_hi + s, 0.0, self.obstacle_height),
            *[Box(**b) if isinstance(b, dict) else b for b in self.obstacles],
        ]

    def target(self, distance: float) -> tuple[float, float, float, float]:
        """(x0, x1, y0, y1) of the target rectangle at the end of the L."""
        xc, yc = self.start_x + distance, self.end_y
        return (
            xc - self.target_length / 2,
            xc + self.target_length / 2,
            yc - self.target_width / 2,
            yc + self.target_width / 2,
        )

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict) -> Course:
        data = dict(data)
        data["obstacles"] = tuple(Box(**b) for b in data.get("obstacles", ()))
        unknown = set(data) - set(cls.__dataclass_fields__)
        if unknown:
            raise ValueError(f"course: unknown field(s) {', '.join(sorted(unknown))}")
        return replace(cls(), **data)

    @classmethod
    def load(cls, path: str | Path) -> Course:
        return cls.from_dict(json.loads(Path(path).read_text()))


def residual_curve(c, axis: str, distances: np.ndarray, duration: float = 30.0) -> np.ndarray:
    """Peak-to-peak residual (m, the larger hook) of unshaped moves of each distance."""
    from plant import simulate_move

    out = []
    for d in distances:
        r = simulate_move(c, **{axis: float(d)}, duration=duration).residual_pp_m
        out.append(max(r["hook1"]["total"], r["hook2"]["total"]))
    return np.array(out)


def trolley_leg(c, lo: float = LEG_Y_RANGE[0], hi: float = LEG_Y_RANGE[1]) -> float:
    """The trolley distance in lo-hi (0.05 m grid) with the largest unshaped residual."""
    return _trolley_leg(json.dumps(c.to_dict(), sort_keys=True), lo, hi)


@lru_cache(maxsize=16)
def _trolley_leg(key: str, lo: float, hi: float) -> float:
    from plant import CraneConfig

    c = CraneConfig.from_dict(json.loads(key))
    ds = np.round(np.arange(lo, hi + 1e-9, 0.05), 2)
    return float(ds[int(np.argmax(residual_curve(c, "trolley", ds)))])


def inside(point: tuple[float, float], rect: tuple[float, float, float, float]) -> bool:
    x, y = point
    return rect[0] <= x <= rect[1] and rect[2] <= y <= rect[3]
