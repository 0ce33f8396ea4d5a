"""Mass properties of payload plate + hooks as one rigid body, in closed form.

Plate coordinates: u along the hook line from hook 1 (0..L), w downward from the
hook line (0..h(u), h(u) = W1 + (W2 - W1) u / L). Body frame: origin at the
composite centre of mass, x = plate normal, y = hook line (hook 1 -> hook 2),
z = up in the plate. A plate point (u, w) sits at body (0, u - c_u, c_w - w).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .config import CraneConfig


@dataclass(frozen=True)
class RigidBody:
    mass: float  # kg, plate + both hooks
    inertia: np.ndarray  # 3x3 body-frame inertia about the composite COM, kg m^2
    hook_1: np.ndarray  # body-frame positions, m
    hook_2: np.ndarray
    plate_com: np.ndarray
    end_1: np.ndarray  # bottom corners below each hook (laser pointer spots)
    end_2: np.ndarray
    com_uw: tuple[float, float]  # composite COM in plate coordinates


def plate_moments(L: float, w1: float, w2: float) -> dict[str, float]:
    """Area moments of the right trapezoid: integrals of 1, u, w, u^2, w^2, u w dA."""
    d = w2 - w1
    return {
        "A": L * (w1 + w2) / 2,
        "u": w1 * L**2 / 2 + d * L**2 / 3,
        "w": L * (w1**2 + w1 * w2 + w2**2) / 6,
        "uu": w1 * L**3 / 3 + d * L**3 / 4,
        "ww": L * (w1 + w2) * (w1**2 + w2**2) / 12,
        "uw": (w1**2 * L**2 / 2 + 2 * w1 * d * L**2 / 3 + d**2 * L**2 / 4) / 2,
    }


def rigid_body(c: CraneConfig) -> RigidBody:
    """Plate plus point-mass hooks at its top corners."""
    L, w1, w2, M = c.payload_length, c.payload_width_1, c.payload_width, c.payload_mass
    mo = plate_moments(L, w1, w2)
    rho = M / mo["A"]
    m1, m2 = c.hook_mass_1, c.hook_mass_2
    mt = M + m1 + m2
    pu, pw = mo["u"] / mo["A"], mo["w"] / mo["A"]  # plate centroid
    cu = (M * pu + m2 * L) / mt
    cw = M * pw / mt
    # Second moments about the composite COM in plate coords (y = u - cu, z = cw - w)
    syy = rho * (mo["uu"] - 2 * cu * mo["u"] + cu**2 * mo["A"]) + m1 * cu**2 + m2 * (L - cu) ** 2
    szz = rho * (mo["ww"] - 2 * cw * mo["w"] + cw**2 * mo["A"]) + (m1 + m2) * cw**2
    # sum m y z with z = cw - w
    syz = (
        rho * (cw * mo["u"] - mo["uw"] - cu * cw * mo["A"] + cu * mo["w"])
        + m1 * (-cu) * cw
        + m2 * (L - cu) * cw
    )
    inertia = np.array(
        [[syy + szz, 0.0, 0.0], [0.0, szz, -syz], [0.0, -syz, syy]],
    )

    def at(u: float, w: float) -> np.ndarray:
        return np.array([0.0, u - cu, cw - w])

    return RigidBody(
        mass=mt,
        inertia=inertia,
        hook_1=at(0.0, 0.0),
        hook_2=at(L, 0.0),
        plate_com=at(pu, pw),
        end_1=at(0.0, w1),
        end_2=at(L, w2),
        com_uw=(cu, cw),
    )


def plate_outline(c: CraneConfig) -> np.ndarray:
    """Body-frame corners of the plate in order round its edge (3 or 4 of them)."""
    b = rigid_body(c)
    if c.payload_width_1 > 0:
        return np.array([b.hook_1, b.hook_2, b.end_2, b.end_1])
    return np.array([b.hook_1, b.hook_2, b.end_2])
