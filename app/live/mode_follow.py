"""The live crane's modes as they are now: they follow the cable lengths.

Hoisting changes every mode. The follower answers "what are the modes now" from a
ModeMap of the configuration (built once in the background, off the GIL, by the
`build_map` it is given) while the hoists move, and from an exact modal analysis
once they stand still. Without a map yet (or headless, without a builder) it runs
the exact analysis, at most every EXACT_EVERY_S while the hoists move.
"""

from __future__ import annotations

import sys
import threading
import time
from collections.abc import Callable

from plant import CraneConfig, Mode, ModeMap, modes

TOLERANCE_M = 1e-4  # cable length changes below this do not count as hoisting
EXACT_EVERY_S = 0.1  # an exact analysis costs milliseconds: at most 10 Hz while moving


def map_key(c: CraneConfig) -> str:
    """What a ModeMap depends on: everything but the cable lengths and start position."""
    d = c.to_dict()
    for k in ("cable_length_1", "cable_length_2", "start_x", "start_y"):
        d.pop(k)
    return repr(sorted(d.items()))


class SharedMaps:
    """One build per configuration, whichever crane asks (the cranes of `serve --cranes`
    mostly share one), the last KEPT configurations kept; builds run one at a time."""

    KEPT = 8

    def __init__(self, build: Callable[[CraneConfig], ModeMap]) -> None:
        self._build = build
        self._lock = threading.Lock()
        self._maps: dict[str, ModeMap] = {}

    def __call__(self, c: CraneConfig) -> ModeMap:
        key = map_key(c)
        with self._lock:
            if key not in self._maps:
                if len(self._maps) >= self.KEPT:
                    self._maps.pop(next(iter(self._maps)))  # the oldest configuration's
                self._maps[key] = self._build(c)
            return self._maps[key]


class ModeFollower:
    def __init__(self, build_map: Callable[[CraneConfig], ModeMap] | None = None) -> None:
        self._build_map = build_map
        self._lock = threading.Lock()
        self._generation = 0
        self._map: ModeMap | None = None
        self._map_ready = threading.Event()  # set when the present configuration's map is
        self._last_exact = -1e9
        self.config: CraneConfig | None = None
        self.modes: list[Mode] = []
        self.lengths = (0.0, 0.0)
        self.exact = True  # the modes are an exact analysis at `lengths`

    @property
    def has_map(self) -> bool:
        return self._map is not None

    def wait_for_map(self, timeout: float) -> bool:
        """Block until the present configuration's map is built; False on timeout."""
        return self._map_ready.wait(timeout)

    def modes_at(self, l1: float, l2: float) -> list[Mode] | None:
        """The map's modes at other cable lengths, or None without a map."""
        with self._lock:
            mode_map = self._map
        return None if mode_map is None else mode_map.at(l1, l2)

    def reset(self, c: CraneConfig, ms: list[Mode]) -> None:
        """A new configuration, with its exact modes; its map is built in the background."""
        with self._lock:
            same = self.config is not None and map_key(self.config) == map_key(c)
            self.config, self.modes, self.exact = c, list(ms), True
            self.lengths = (c.cable_length_1, c.cable_length_2)
            if same:
                return  # a reset or a move of the start: the map still holds
            self._generation += 1
            gen = self._generation
            self._map = None
            self._map_ready.clear()
        if self._build_map is not None:
            threading.Thread(
                target=self._build, args=(c, gen), name="dualhoist-modemap", daemon=True
            ).start()

    def _build(self, c: CraneConfig, gen: int) -> None:
        try:
            built = self._build_map(c)
        except Exception as exc:  # noqa: BLE001 - without a map exact analyses still follow
            print(f"dualhoist: no mode map for this crane ({exc!r}); the modes follow "
                  "hoisting by exact analyses at 10 Hz", file=sys.stderr)  # fmt: skip
            return
        with self._lock:
            if gen == self._generation:
                self._map = built
                self._map_ready.set()

    def update(self, l1: float, l2: float, hoists_still: bool) -> bool:
        """The cable lengths now; True when the modes changed."""
        moved = max(abs(l1 - self.lengths[0]), abs(l2 - self.lengths[1])) > TOLERANCE_M
        if not moved and (self.exact or not hoists_still):
            return False
        with self._lock:
            mode_map, c = self._map, self.config
        if hoists_still or mode_map is None:
            now = time.monotonic()
            if not hoists_still and now - self._last_exact < EXACT_EVERY_S:
                return False
            self._last_exact = now
            try:
                ms = modes(c.replace(cable_length_1=float(l1), cable_length_2=float(l2)))
            except ValueError:
                return False  # no sound equilibrium at this instant: keep the last modes
            exact = True
        else:
            ms, exact = mode_map.at(l1, l2), False
        self.modes, self.lengths, self.exact = ms, (float(l1), float(l2)), exact
        return True
