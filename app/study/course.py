"""The obstacle course: start, two obstacles the payload passes between, a target.

Courses are data (JSON). The thesis-like default: the payload starts at rest, two
obstacle posts stand SD_obs = 3.5 m apart (across the path) halfway to the target, and
the target is a rectangle around the point one move distance along the bridge.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path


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
    start_y: float = 4.25  # trolley midpoint, m
    obstacle_gap: float = 3.5  # SD_obs: clear distance between the two posts, m
    obstacle_size: float = 0.3  # posts are square, m
    obstacle_height: float = 2.0
    target_length: float = 0.3  # along x, m: tighter than the residual sway of an unshaped move
    target_width: float = 3.2  # along y, m
    settle_s: float = 2.0  # both marks inside this long ends the trial
    obstacles: tuple = field(default=())  # extra obstacles (Box), beyond the two posts

    def __post_init__(self) -> None:
        for name in ("obstacle_gap", "obstacle_size", "target_length", "target_width", "settle_s"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name}: must be positive")

    def posts(self, distance: float) -> list[Box]:
        """The two posts halfway along a move of `distance` m (bridge direction)."""
        xc = self.start_x + distance / 2
        s, g = self.obstacle_size, self.obstacle_gap
        y_lo, y_hi = self.start_y - g / 2, self.start_y + g / 2
        return [
            Box(xc - s / 2, xc + s / 2, y_lo - s, y_lo, 0.0, self.obstacle_height),
            Box(xc - s / 2, xc + s / 2, y_hi, y_hi + s, 0.0, self.obstacle_height),
            *[Box(**b) if isinstance(b, dict) else b for b in self.obstacles],
        ]

    def target(self, distance: float) -> tuple[float, float, float, float]:
        """(x0, x1, y0, y1) of the target rectangle for a move of `distance` m."""
        xc = self.start_x + distance
        return (
            xc - self.target_length / 2,
            xc + self.target_length / 2,
            self.start_y - self.target_width / 2,
            self.start_y + self.target_width / 2,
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


def inside(point: tuple[float, float], rect: tuple[float, float, float, float]) -> bool:
    x, y = point
    return rect[0] <= x <= rect[1] and rect[2] <= y <= rect[3]
