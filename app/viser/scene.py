"""The 3D scene in viser: workspace, rails, bridge, trolleys, cables, hooks, payload
plate in its real shape, and the laser marks on the floor. Poses update in place. While
the crane moves or coasts through its shapers, translucent ghost marks and a payload
outline show where it will stop if let go now."""

from __future__ import annotations

import numpy as np
import viser

from app.live.record import RCOL
from app.live.snapshot import AxisState, Snapshot
from app.viser.scene_meshes import box, unit_sphere
from plant import CraneConfig, Simulator
from plant.body import plate_outline, rigid_body
from plant.geometry import quat_to_matrix

RAIL_COLOR = (120, 120, 130)
BRIDGE_COLOR = (240, 190, 40)
TROLLEY_COLOR = (60, 90, 160)
PAYLOAD_COLOR = (200, 110, 60)
LASER_COLOR = (255, 30, 30)
HOOK_R = 0.1  # m
LASER_R = 0.09  # m
HOOK_COLOR = (70, 70, 70)
GHOST_OPACITY = 0.35
# the one batched sphere node's instances: hooks, laser dots, ghost marks
HOOKS, LASERS, GHOSTS = slice(0, 2), slice(2, 4), slice(4, 6)
BALL_R = np.array([HOOK_R, HOOK_R, LASER_R, LASER_R, LASER_R, LASER_R])
# a pose that moved less than this since it was sent is not sent again (a crane at rest
# costs no message; viser's own check, np.allclose, costs a message's worth of CPU)
SEND_EPS_M = 1e-6
TENSION_M = 1.0  # m of arrow per suspended weight: at rest the two arrows' rise sums to it
TENSION_COLOR = (20, 150, 60)


def plate_mesh(c: CraneConfig) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (body frame) and faces (a fan) of the payload plate."""
    verts = plate_outline(c)
    faces = np.array([[0, k, k + 1] for k in range(1, len(verts) - 1)])
    return verts, faces


class CraneScene:
    """Scene nodes for one crane; update(snapshot) moves them."""

    def __init__(self, server: viser.ViserServer, c: CraneConfig) -> None:
        self.server = server
        s = server.scene
        s.set_up_direction("+z")
        lim = c.limits
        X, Y, H = lim.workspace_x, lim.workspace_y, c.suspension_height
        self.H = H
        s.add_grid(
            "/floor",
            width=X,
            height=Y,
            position=(X / 2, Y / 2, 0.0),
            cell_size=0.5,
            section_size=1.0,
            plane_color=(235, 235, 235),
            plane_opacity=0.6,
        )
        for i, y in enumerate((-0.15, Y + 0.15)):
            s.add_box(
                f"/rails/{i}",
                dimensions=(X, 0.12, 0.12),
                position=(X / 2, y, H + 0.2),
                color=RAIL_COLOR,
            )
            for j, x in enumerate((0.0, X)):
                s.add_box(
                    f"/rails/post{i}{j}",
                    dimensions=(0.12, 0.12, H + 0.2),
                    position=(x, y, (H + 0.2) / 2),
                    color=RAIL_COLOR,
                )
        # the pendant's directions, on the floor at the workspace edges: +x / -x is the
        # bridge's travel, +y / -y the trolleys' (the buttons say the same)
        self.direction_labels = {
            text: s.add_label(f"/directions/{name}", text, position=pos,
                              anchor="center-center", font_screen_scale=1.4)
            for name, text, pos in (("px", "+x (bridge)", (X + 0.5, Y / 2, 0.05)),
                                    ("mx", "-x (bridge)", (-0.5, Y / 2, 0.05)),
                                    ("py", "+y (trolley)", (X / 2, Y + 0.6, 0.05)),
                                    ("my", "-y (trolley)", (X / 2, -0.6, 0.05)))
        }  # fmt: skip
        self.bridge = s.add_box(
            "/bridge",
            dimensions=(0.25, Y + 0.3, 0.18),
            position=(c.start_x, Y / 2, H + 0.3),
            color=BRIDGE_COLOR,
        )
        verts, faces = box((0.4, 0.35, 0.2))
        self.trolleys = s.add_batched_meshes_simple(
            "/trolleys", verts, faces, batched_wxyzs=np.tile((1.0, 0.0, 0.0, 0.0), (2, 1)),
            batched_positions=np.zeros((2, 3)), batched_colors=TROLLEY_COLOR,
            flat_shading=True, lod="off",
        )  # fmt: skip
        self.cables = s.add_line_segments(
            "/cables", points=np.zeros((2, 2, 3)), colors=(30, 30, 30), thickness=0.015
        )
        # hooks, laser dots and ghost marks: one node, one message a frame. The hooks and
        # dots are big enough to follow from the default three-quarter view; a hidden
        # ghost mark has scale 0
        verts, faces = unit_sphere()
        self._ball_pos = np.zeros((6, 3))
        self._ghost_shown = False
        self.balls = s.add_batched_meshes_simple(
            "/balls", verts, faces, batched_wxyzs=np.tile((1.0, 0.0, 0.0, 0.0), (6, 1)),
            batched_positions=self._ball_pos.copy(), batched_scales=self._ball_scales(),
            batched_colors=np.array([HOOK_COLOR] * 2 + [LASER_COLOR] * 4, np.uint8),
            batched_opacities=np.array([1.0] * 4 + [GHOST_OPACITY] * 2), lod="off",
        )  # fmt: skip
        self.beams = s.add_line_segments(
            "/laser_beams", points=np.zeros((2, 2, 3)), colors=LASER_COLOR, thickness=0.004
        )
        # cable tensions on the hooks, along the cables (off until asked for)
        self.tension_arrows = s.add_arrows(
            "/tensions", points=np.zeros((2, 2, 3)), colors=TENSION_COLOR, shaft_radius=0.03,
            head_radius=0.07, head_length=0.12, visible=False,
        )  # fmt: skip
        # where the crane will stop if let go now: ghost marks (balls) and payload outline
        self.ghost_outline = s.add_line_segments(
            "/ghost/outline", points=np.zeros((1, 2, 3)), colors=PAYLOAD_COLOR, thickness=0.01,
            visible=False,
        )  # fmt: skip
        self.payload = None
        self.replaying = False  # a trial's replay holds the view: live updates wait
        self.drawn: dict = {}
        self._sent: dict[str, np.ndarray] = {}  # what each pose was when last sent
        self.course_nodes: list = []  # a study trial's posts, then its target
        self._contact: dict = {}
        self.set_config(c)

    def show_course(self, course, distance: float) -> None:
        """Draw (or redraw) the two posts and the target for a move of `distance` m."""
        for h in self.course_nodes:
            h.remove()
        self.course_nodes = []
        s = self.server.scene
        for i, b in enumerate(course.posts(distance)):
            self.course_nodes.append(
                s.add_box(
                    f"/course/post{i}",
                    dimensions=(b.x1 - b.x0, b.y1 - b.y0, b.z1 - b.z0),
                    position=((b.x0 + b.x1) / 2, (b.y0 + b.y1) / 2, (b.z0 + b.z1) / 2),
                    color=(90, 160, 90),
                )
            )
        x0, x1, y0, y1 = course.target(distance)
        self.course_nodes.append(
            s.add_box(
                "/course/target",
                dimensions=(x1 - x0, y1 - y0, 0.01),
                position=((x0 + x1) / 2, (y0 + y1) / 2, 0.005),
                color=(60, 200, 60),
                opacity=0.5,
            )
        )
        self._contact = {}

    def show_contacts(self, contacts: dict) -> None:
        """Posts turn red while something touches them."""
        for i, hit in contacts.items():
            if self._contact.get(i) != hit and i < len(self.course_nodes) - 1:
                self.course_nodes[i].color = (220, 40, 40) if hit else (90, 160, 90)
            self._contact[i] = hit

    def set_config(self, c: CraneConfig) -> None:
        if self.payload is not None:
            self.payload.remove()
        for key in ("payload.position", "payload.wxyz"):  # a new node: send its pose
            self._sent.pop(key, None)
        verts, faces = plate_mesh(c)
        self.payload = self.server.scene.add_mesh_simple(
            "/payload",
            vertices=verts,
            faces=faces,
            color=PAYLOAD_COLOR,
            side="double",
            flat_shading=True,
        )
        self._weight = (c.payload_mass + c.hook_mass_1 + c.hook_mass_2) * c.gravity
        b = rigid_body(c)
        self._ends = (b.end_1, b.end_2)
        # the rest pose, relative to the bridge and the trolleys' midpoint: a ghost is
        # that pose moved to the predicted stop
        rest = Simulator(c).pose()
        origin = np.array([c.start_x, c.start_y, 0.0])
        self._rest_marks = [np.array([m[0], m[1], 0.01]) - origin for m in rest.marks]
        ring = rest.com + plate_outline(c) @ rest.R.T - origin
        self._rest_outline = np.stack([ring, np.roll(ring, -1, axis=0)], axis=1)

    def update(self, snap: Snapshot) -> None:
        """The live crane as the snapshot has it (nothing while a replay holds the view)."""
        if self.replaying:
            return
        with self.server.atomic():
            tr, hk, pl = snap.trolleys, snap.hooks, snap.payload
            self._draw(tr.trolley1, tr.trolley2, hk.hook1, hk.hook2, pl.com, pl.quat, snap.laser)
            if self.tension_arrows.visible:
                self.tension_points_update(snap)
            self._ghost(snap.axes)
            self._send_balls()

    def show_row(self, row) -> None:
        """One sample of a trial's motion record (app.live.record) in the scene."""
        r = np.asarray(row, float)

        def vec(*names: str) -> np.ndarray:
            return r[[RCOL[n] for n in names]]

        with self.server.atomic():
            self._draw(vec("top_1_x", "top_1_y", "top_1_z"), vec("top_2_x", "top_2_y", "top_2_z"),
                       vec("hook_1_x", "hook_1_y", "hook_1_z"),
                       vec("hook_2_x", "hook_2_y", "hook_2_z"), vec("com_x", "com_y", "com_z"),
                       vec("quat_w", "quat_x", "quat_y", "quat_z"),
                       (vec("mark_1_x", "mark_1_y"), vec("mark_2_x", "mark_2_y")))  # fmt: skip
            self._show_ghost(False)  # no live prediction
            self._send_balls()

    def _put(self, key: str, node, attr: str, value) -> None:  # noqa: ANN001 - a viser handle
        """Send a pose (or points) only if it moved SEND_EPS_M since it was last sent."""
        v = np.array(value, np.float64)  # a copy: the caller may change its array in place
        last = self._sent.get(key)
        if last is not None and last.shape == v.shape and np.abs(v - last).max() <= SEND_EPS_M:
            return
        self._sent[key] = v
        setattr(node, attr, v.astype(np.float32) if attr == "points" else v)

    def _draw(self, top1, top2, hook1, hook2, com, quat, marks) -> None:
        t1, t2 = np.asarray(top1, float), np.asarray(top2, float)
        h1, h2 = np.asarray(hook1, float), np.asarray(hook2, float)
        com, quat = np.asarray(com, float), np.asarray(quat, float)
        # what was drawn, at full precision (viser sends float32)
        self.drawn = {"tops": (t1, t2), "hooks": (h1, h2), "com": com, "quat": quat}
        self._put("bridge", self.bridge, "position",
                  (0.5 * (t1[0] + t2[0]), self.bridge.position[1], self.H + 0.3))  # fmt: skip
        self._put("trolleys", self.trolleys, "batched_positions",
                  [(t1[0], t1[1], self.H + 0.1), (t2[0], t2[1], self.H + 0.1)])  # fmt: skip
        self._put("cables", self.cables, "points", [[t1, h1], [t2, h2]])
        self._put("payload.position", self.payload, "position", com)
        self._put("payload.wxyz", self.payload, "wxyz", quat)
        R = quat_to_matrix(quat)
        beams = []
        self._ball_pos[HOOKS] = h1, h2
        for i, (end, mark) in enumerate(zip(self._ends, marks)):
            self._ball_pos[LASERS.start + i] = (mark[0], mark[1], 0.01)
            beams.append([com + R @ end, [mark[0], mark[1], 0.0]])
        self._put("beams", self.beams, "points", beams)

    def _ball_scales(self) -> np.ndarray:
        shown = np.ones(6)
        shown[GHOSTS] = 1.0 if self._ghost_shown else 0.0
        return BALL_R * shown

    def _send_balls(self) -> None:
        self._put("balls", self.balls, "batched_positions", self._ball_pos)

    def _show_ghost(self, show: bool) -> None:
        if show != self._ghost_shown:
            self._ghost_shown = show
            self.balls.batched_scales = self._ball_scales()
        if self.ghost_outline.visible != show:
            self.ghost_outline.visible = show

    def hook_positions(self) -> np.ndarray:
        """The hooks as the scene last sent them (2 x 3, float32)."""
        return np.array(self.balls.batched_positions[HOOKS])

    def ghost_marks(self) -> np.ndarray | None:
        """The ghost laser marks as drawn (2 x 3), or None while no ghost shows."""
        return np.array(self.balls.batched_positions[GHOSTS]) if self._ghost_shown else None

    def tension_points_update(self, snap: Snapshot) -> None:
        trolleys = (np.array(snap.trolleys.trolley1), np.array(snap.trolleys.trolley2))
        hooks = (np.array(snap.hooks.hook1), np.array(snap.hooks.hook2))
        self.tension_arrows.points = self.tension_points(trolleys, hooks, snap.tensions_n).astype(
            np.float32
        )

    def show_tensions(self, on: bool) -> None:
        self.tension_arrows.visible = on

    def tension_points(self, trolleys, hooks, tensions) -> np.ndarray:
        """Arrow (start, end) per cable: from the hook toward its trolley, TENSION_M long
        per suspended weight of tension (a slack cable: no arrow)."""
        out = np.zeros((2, 2, 3))
        for i, (t, h, tn) in enumerate(zip(trolleys, hooks, tensions)):
            d = np.asarray(t, float) - np.asarray(h, float)
            out[i, 0] = out[i, 1] = h
            out[i, 1] += TENSION_M * max(float(tn), 0.0) / self._weight * d / np.linalg.norm(d)
        return out

    def _ghost(self, axes: dict[str, AxisState]) -> None:
        """Show the predicted stop while the bridge or trolleys still move (or coast)."""

        def xy(key: str) -> np.ndarray:
            mid = 0.5 * (getattr(axes["trolley_1"], key) + getattr(axes["trolley_2"], key))
            return np.array([getattr(axes["bridge"], key), mid])

        known = all(axes[k].stop_at is not None for k in ("bridge", "trolley_1", "trolley_2"))
        show = known and bool(np.max(np.abs(xy("stop_at") - xy("position"))) > 0.01)
        stop = xy("stop_at") if show else None
        if show:
            at = np.array([stop[0], stop[1], 0.0])
            for i, rel in enumerate(self._rest_marks):
                self._ball_pos[GHOSTS.start + i] = at + rel
            self._put("ghost_outline", self.ghost_outline, "points", self._rest_outline + at)
        self._show_ghost(show)
