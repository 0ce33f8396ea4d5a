"""The thesis' course (Fig. 5.2) from geometry: the posts stop a move that skips the
trolley leg, and a swinging payload's contacts are counted one per contact."""

import numpy as np
import pytest

from app.live.runtime import Runtime
from app.study.course import Course
from app.study.protocols import CBO_DISTANCES, study_config
from app.study.trials import TrialMonitor, TrialSpec
from plant.body import plate_outline


def plate_samples(rt: Runtime, n: int = 25) -> np.ndarray:
    """Points covering the payload plate (a triangle) in the world, now."""
    pose = rt.pose()
    a, b, c = (pose.com + pose.R @ v for v in plate_outline(rt.config))
    u, w = np.meshgrid(np.linspace(0, 1, n), np.linspace(0, 1, n))
    keep = u + w <= 1
    u, w = u[keep], w[keep]
    return a + u[:, None] * (b - a) + w[:, None] * (c - a)


def inside_box(pts: np.ndarray, box) -> np.ndarray:
    lo, hi = np.array([box.x0, box.y0, box.z0]), np.array([box.x1, box.y1, box.z1])
    return np.all((pts >= lo) & (pts <= hi), axis=1)


def sweep_hits(pts: np.ndarray, boxes, dx: float, dy: float = 0.0) -> bool:
    """Does the plate, translated by dy and then swept along x by 0..dx, touch a box?"""
    for s in np.linspace(0.0, dx, 400):
        moved = pts + np.array([s, dy, 0.0])
        if any(inside_box(moved, b).any() for b in boxes):
            return True
    return False


def test_default_course_blocks_a_bridge_move_that_skips_the_trolley_leg():
    cfg = study_config()
    course = Course().resolved(cfg)
    assert 1.0 <= course.leg_y <= 2.5  # chosen on the model's trolley residual curve
    rt = Runtime(cfg.replace(start_x=course.start_x, start_y=course.start_y))
    pts = plate_samples(rt)
    assert pts[:, 2].max() < course.obstacle_height  # the plate hangs below the post tops
    for d in CBO_DISTANCES:
        posts = course.posts(d)[:2]
        assert sweep_hits(pts, posts, d)  # straight along the bridge: it strikes a post
        assert not sweep_hits(pts, posts, d, dy=course.leg_y)  # the L passes between them


def test_a_swinging_payload_is_counted_once_per_contact():
    """Parked beside a post, swinging toward it: every swing into the post is one
    collision, however many physics steps it lasts. The reference count comes from
    points on the plate, not from the monitor's separating-axis test."""
    course = Course(leg_y=1.2)
    d = 1.6
    post = course.posts(d)[0]  # the one on the -y side
    cfg = study_config()
    probe = Runtime(cfg)
    below = plate_samples(probe)[:, 1].min() - cfg.start_y  # plate edge from the trolleys
    park_y = post.y1 + 0.03 - below  # the edge 3 cm clear of the post's face at rest
    cfg = cfg.replace(start_x=0.5 * (post.x0 + post.x1), start_y=park_y + 0.3)
    rt = Runtime(cfg, rate_hz=200)
    rt.set_shaper("trolley", None, None, False)  # unshaped: the move leaves a swing
    rt.set_pendant_mode("step")
    rt.set_steps(step_y=0.3)
    mon = TrialMonitor(rt, course, TrialSpec(d, shaped=False))
    rt.press("trolley", -1, source="test")  # 0.3 m toward the post: it swings on
    contacts, was, ticks_in = 0, False, 0
    for _ in range(int(20 / 0.02)):
        rt.advance(0.02, publish=False)
        mon.update()
        now = bool(inside_box(plate_samples(rt, 15), post).any())
        contacts += now and not was
        ticks_in += now
        was = now
    assert contacts >= 2  # it swung into the post more than once
    assert mon.collisions == contacts
    assert ticks_in > 3 * contacts  # each contact lasted several steps: counted once
    assert mon.state == "running"


@pytest.mark.parametrize("field,value", [("leg_y", -1.0), ("posts_at", 1.2)])
def test_course_fields_are_checked(field, value):
    with pytest.raises(ValueError, match=field):
        Course(**{field: value})
