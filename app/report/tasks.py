"""The report's sweeps as sweep-engine tasks: top-level functions of picklable points,
so the same rows run on Dask workers (a LocalCluster, or a cluster) or here."""

from __future__ import annotations

import numpy as np

from app.design.follow import schedule
from app.sysid.procedure import identify_amplitudes, identify_frequencies
from plant import CraneConfig, axis_modes, modes, run_segments, simulate_move, step_amplitudes
from plant.body import rigid_body
from plant.geometry import crane_pose
from plant.modal import displaced_state, modal_coordinates


def _shaper(spec, c: CraneConfig, axis: str, hoist: tuple):
    """A point's shaper: None, [times, amplitudes], or "follow" (length-scheduled ZV,
    built here: a schedule is a closure and does not travel)."""
    if spec is None:
        return None
    if spec == "follow":
        return schedule(c, axis, hoist)
    return np.asarray(spec[0], float), np.asarray(spec[1], float)


def move_rows(_: object, chunk: list[tuple[int, dict]]) -> list[dict]:
    """simulate_move at each point: {"config": CraneConfig dict, "labels": {...}, and
    simulate_move's own keywords}; the row is the labels and each hook's total p-p."""
    out = []
    for i, p in chunk:
        c = CraneConfig.from_dict(p["config"])
        hoist = tuple(p.get("hoist_to", (None, None)))
        kw = {k: p[k] for k in ("trolley", "bridge", "pause", "duration") if k in p}
        for axis in ("trolley", "bridge"):
            kw[f"{axis}_shaper"] = _shaper(p.get(f"{axis}_shaper"), c, axis, hoist)
        r = simulate_move(c, hoist_to=hoist, **kw).residual_pp_m
        out.append({"index": i, **p["labels"], "hook1": r["hook1"]["total"],
                    "hook2": r["hook2"]["total"]})  # fmt: skip
    return out


def coupling_rows(_: object, chunk: list[tuple[int, dict]]) -> list[dict]:
    """A free swing released in one mode ({"config", "mode", "release_deg", "duration"}):
    the largest other modal coordinate over the released one's, and the record."""
    out = []
    for i, p in chunk:
        c = CraneConfig.from_dict(p["config"])
        w = np.zeros(4)
        w[p["mode"]] = 0.01
        # scale the release so the largest hook angle is release_deg (linear in w)
        y, dp, _ = displaced_state(c, w)
        pose = crane_pose(y[0:3], y[3:7], dp, rigid_body(c), c.suspension_height)
        seen = max(abs(float(pose.angles[k])) for k in ("phi_1", "phi_2", "theta_1", "theta_2"))
        w[p["mode"]] = 0.01 * np.radians(p["release_deg"]) / seen
        tr = run_segments(c, np.array([0.0, p["duration"]]), np.zeros((1, 6)),
                          state=displaced_state(c, w), record_every=5)  # fmt: skip
        eta = modal_coordinates(c, tr.com, tr.quat)
        amp = np.abs(eta).max(axis=0)
        seen = tr.angles(c.suspension_height)  # the hook angles a camera would see
        phi = np.degrees(np.vstack([seen["phi_1"], seen["phi_2"]]))
        out.append({"index": i, "ratio": float(np.delete(amp, p["mode"]).max() / amp[p["mode"]]),
                    "t": tr.t, "eta": eta, "phi": phi})  # fmt: skip
    return out


def mode_rows(_: object, chunk: list[tuple[int, dict]]) -> list[dict]:
    """The bridge modes of one configuration ({"config", "identify", "record_s"}): modal
    analysis, undamped and damped, the model's per-impulse hook amplitudes and, where
    asked, the thesis' identification (frequencies, then SMA runs for amplitudes)."""
    out = []
    for i, p in chunk:
        c = CraneConfig.from_dict(p["config"])
        ms = axis_modes(c, "bridge")
        all_hz = [m.frequency_hz for m in modes(c)]
        per_step = np.degrees(step_amplitudes(c, "bridge"))  # rows in all_hz order
        damped = axis_modes(c.replace(damping=True), "bridge")
        found = []
        if p["identify"]:
            ident = identify_frequencies(c, "bridge", record_s=p["record_s"])
            amps = identify_amplitudes(c, ident, record_s=p["record_s"]) if ident.modes else []
            found = [(m["frequency_hz"], a["per_impulse_deg"]) for m, a in zip(ident.modes, amps)]
        rows = []
        for m in ms:
            f = m.frequency_hz
            k = int(np.argmin([abs(x - f) for x in all_hz]))
            d = min(damped, key=lambda e: abs(e.frequency_hz - f))
            idf, ida = None, [None, None]
            near = [x for x in found if abs(x[0] - f) < 0.05 * f]
            if near:
                idf, ida = min(near, key=lambda x: abs(x[0] - f))
            rows.append({"modal_hz": f, "identified_hz": idf, "model_deg": per_step[k].tolist(),
                         "shape": {n: float(x) for n, x in m.shape.items()},
                         "identified_deg": list(ida), "damped_hz": d.frequency_hz,
                         "damped_zeta": d.damping_ratio})  # fmt: skip
        out.append({"index": i, "modes": rows})
    return out
