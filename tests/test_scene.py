"""Issue 18: the scene labels the pendant's directions where they point."""

import numpy as np
import pytest
import viser

from app.viser.scene import CraneScene
from plant import nominal


def test_direction_labels_sit_where_their_buttons_drive():
    c = nominal()
    server = viser.ViserServer(port=0, verbose=False)
    try:
        labels = CraneScene(server, c).direction_labels
    finally:
        server.stop()
    assert set(labels) == {"+x (bridge)", "-x (bridge)", "+y (trolley)", "-y (trolley)"}
    lim = c.limits
    pos = {k: np.asarray(h.position) for k, h in labels.items()}
    # past the workspace on the side each button moves the crane toward
    assert pos["+x (bridge)"][0] > lim.workspace_x and pos["-x (bridge)"][0] < 0
    assert pos["+y (trolley)"][1] > lim.workspace_y and pos["-y (trolley)"][1] < 0
    assert all(abs(p[2]) < 0.2 for p in pos.values())  # on the floor


def test_camera_presets_look_where_they_say():
    from app.viser.camera import VIEWS, view

    c = nominal()
    lim = c.limits
    over = view(VIEWS[1], c)
    d = np.subtract(over["look_at"], over["position"])
    assert d[0] == d[1] == 0 and d[2] < -10  # straight down from above the whole floor
    assert over["look_at"][:2] == (lim.workspace_x / 2, lim.workspace_y / 2)
    com = np.array([3.0, 2.0, 0.5])
    follow = view(VIEWS[2], c, com)
    assert follow["look_at"] == tuple(com)
    assert np.linalg.norm(np.subtract(follow["position"], com)) > 3  # from a little away
    assert view(VIEWS[0], c)["up"] == (0.0, 0.0, 1.0)


def test_tension_arrows_run_along_the_cables_and_balance_the_weight_at_rest():
    """At rest the cables carry the payload and both hooks: the arrows' vertical rise,
    in suspended weights, sums to one (statics), and each points from hook to trolley."""
    from app.live.runtime import Runtime

    server = viser.ViserServer(port=0, verbose=False)
    try:
        rt = Runtime()
        scene = CraneScene(server, rt.config)
        assert not scene.tension_arrows.visible  # off until asked for
        scene.show_tensions(True)
        snap = rt.snapshot()
        scene.update(snap)
        pts = np.asarray(scene.tension_arrows.points, float)
    finally:
        server.stop()
    from app.viser.scene import TENSION_M

    rise = (pts[:, 1, 2] - pts[:, 0, 2]).sum() / TENSION_M
    assert rise == pytest.approx(1.0, rel=1e-4)
    for i, (tk, hk) in enumerate((("trolley1", "hook1"), ("trolley2", "hook2"))):
        along = np.subtract(getattr(snap.trolleys, tk), getattr(snap.hooks, hk))
        arrow = pts[i, 1] - pts[i, 0]
        assert np.allclose(pts[i, 0], getattr(snap.hooks, hk), atol=1e-5)
        assert np.dot(arrow, along) == pytest.approx(np.linalg.norm(arrow) * np.linalg.norm(along))
