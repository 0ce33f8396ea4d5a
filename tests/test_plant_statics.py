"""Configuration, mass properties and equilibrium against hand derivations."""

import numpy as np
import pytest

from plant import CraneConfig, equilibrium, nominal, preset, study
from plant.body import rigid_body

G = 9.81


def test_presets_match_thesis_tables():
    n, s = nominal(), study()
    assert (n.payload_mass, n.payload_length, n.payload_width) == (7.0, 2.3, 1.2)
    assert (n.cable_length_1, n.cable_length_2, n.trolley_separation) == (1.5, 1.5, 2.3)
    assert n.hook_mass_1 == n.hook_mass_2 == 7.65
    assert (s.payload_length, s.trolley_separation) == (2.4, 2.4)
    assert n.limits.max_accel == 1.0 and n.limits.max_velocity == 0.33
    with pytest.raises(ValueError, match="preset"):
        preset("huge")


def test_plate_mass_properties_against_quadrature():
    c = nominal().replace(payload_shape="trapezoid", payload_width_1=0.5)
    b = rigid_body(c)
    # brute-force: fine grid over the plate, plus the two hook point masses
    L, w1, w2, M = 2.3, 0.5, 1.2, 7.0
    nu, nw = 1200, 800
    u = (np.arange(nu) + 0.5) * L / nu
    pts, area = [], []
    for ui in u:
        h = w1 + (w2 - w1) * ui / L
        w = (np.arange(nw) + 0.5) * h / nw
        pts.append(np.column_stack([np.full(nw, ui), w]))
        area.append(np.full(nw, L / nu * h / nw))
    pts, area = np.vstack(pts), np.concatenate(area)
    m = np.concatenate([area * M / area.sum(), [7.65, 7.65]])
    uw = np.vstack([pts, [[0, 0], [L, 0]]])
    cu, cw = np.average(uw, axis=0, weights=m)
    assert b.com_uw == pytest.approx((cu, cw), abs=1e-6)
    yz = np.column_stack([uw[:, 0] - cu, cw - uw[:, 1]])
    Iyy = np.sum(m * yz[:, 1] ** 2)
    Izz = np.sum(m * yz[:, 0] ** 2)
    Iyz = -np.sum(m * yz[:, 0] * yz[:, 1])
    np.testing.assert_allclose(
        b.inertia, [[Iyy + Izz, 0, 0], [0, Iyy, Iyz], [0, Iyz, Izz]], rtol=1e-5, atol=1e-6
    )


def test_static_tensions_nominal_moment_balance():
    c = nominal()
    eq = equilibrium(c)
    total = (7.0 + 7.65 + 7.65) * G
    assert eq.tensions.sum() == pytest.approx(total, rel=1e-10)
    # triangle centroid at 2/3 L from hook 1: hook 2 carries 2/3 of the plate
    assert eq.tensions[0] == pytest.approx((7.65 + 7.0 / 3) * G, rel=1e-9)
    assert eq.tensions[1] == pytest.approx((7.65 + 2 * 7.0 / 3) * G, rel=1e-9)
    assert eq.pitch == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize(
    "changes", [{"cable_length_1": 1.2}, {"trolley_separation": 2.0}, {"cable_length_2": 2.0}]
)
def test_pitched_equilibrium_balances_forces_and_moments(changes):
    c = nominal().replace(**changes)
    eq = equilibrium(c)
    H = c.suspension_height
    tops = [np.array([eq.bridge_x, y, H]) for y in eq.trolley_y]
    forces = [
        T * (s - h) / np.linalg.norm(s - h)
        for T, s, h in zip(eq.tensions, tops, [eq.hook_1, eq.hook_2])
    ]
    W = np.array([0, 0, -rigid_body(c).mass * G])
    np.testing.assert_allclose(forces[0] + forces[1] + W, 0, atol=1e-8)
    mom = np.cross(eq.hook_1 - eq.com, forces[0]) + np.cross(eq.hook_2 - eq.com, forces[1])
    np.testing.assert_allclose(mom, 0, atol=1e-7)
    # cables keep their lengths, hooks keep the payload length
    assert np.linalg.norm(eq.hook_1 - tops[0]) == pytest.approx(c.cable_length_1, abs=1e-12)
    assert np.linalg.norm(eq.hook_2 - tops[1]) == pytest.approx(c.cable_length_2, abs=1e-12)
    assert np.linalg.norm(eq.hook_2 - eq.hook_1) == pytest.approx(c.payload_length, abs=1e-12)
    if "cable_length_1" in changes:
        assert eq.pitch < 0  # hook 1 rides higher on the shorter cable


@pytest.mark.parametrize(
    "field,value,match",
    [
        ("payload_mass", 0.0, "payload_mass"),
        ("payload_mass", float("nan"), "payload_mass"),
        ("cable_length_1", 3.0, "cable_length_1"),
        ("trolley_separation", 1.0, "trolley_separation"),
        ("trolley_separation", 6.0, "trolley_separation"),
        ("payload_shape", "circle", "payload_shape"),
        ("payload_width_1", 0.5, "payload_width_1"),
        ("hook_mass_2", -1.0, "hook_mass_2"),
        ("bogus", 1.0, "bogus"),
    ],
)
def test_bad_configurations_name_the_field(field, value, match):
    with pytest.raises(ValueError, match=match):
        nominal().replace(**{field: value})


def test_config_round_trip():
    c = nominal().replace(payload_mass=70.0, damping=True, max_accel=0.5)
    assert CraneConfig.from_dict(c.to_dict()) == c
