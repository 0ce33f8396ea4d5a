"""Issue 12: residual sway of moves made while hoisting from 1.5 m, unshaped, with a
ZV fixed at the start lengths, and with the length-scheduled follow shaper."""

from conftest import readme_row, table

from app.design.follow import follow_design, schedule
from plant import CraneConfig, simulate_move

MOVES = {"bridge": 1.2, "trolley": 1.0}


def residual(c: CraneConfig, axis: str, final: float, shaper) -> float:
    r = simulate_move(c, duration=30.0, hoist_to=(final, final),
                      **{axis: MOVES[axis], f"{axis}_shaper": shaper})  # fmt: skip
    return max(r.residual_pp_m[h]["total"] for h in ("hook1", "hook2"))


def test_bench_moves_while_hoisting():
    c = CraneConfig()
    rows, summary = [], []
    for axis in ("bridge", "trolley"):
        fixed = follow_design(c, axis)
        for final in (1.2, 0.9, 0.6):
            hoist = (final, final)
            un = residual(c, axis, final, None)
            fx = residual(c, axis, final, (fixed.times, fixed.amplitudes))
            fo = residual(c, axis, final, schedule(c, axis, hoist))
            rows.append([f"{axis} {MOVES[axis]} m, 1.5 -> {final} m", f"{1e3 * un:.1f}",
                         f"{1e3 * fx:.1f}", f"{1e3 * fo:.1f}"])  # fmt: skip
            summary.append(f"{axis[0]}{final}: {1e3 * un:.0f}/{1e3 * fx:.0f}/{1e3 * fo:.0f}")
    head = ["move", "unshaped", "ZV fixed at 1.5 m", "follow (phase-scheduled ZV)"]
    table("residual sway while hoisting (peak-to-peak, mm)", head, rows)
    readme_row(
        "moves while hoisting from 1.5 m, residual mm unshaped/fixed ZV/follow "
        "(b = bridge 1.2 m, t = trolley 1.0 m, to 1.2/0.9/0.6 m)",
        ", ".join(summary),
    )


def test_bench_live_follow_while_hoisting():
    """The live crane: trolley, then bridge, held 3 s while both hoists run 1.5 -> 0.9 m."""
    from scenarios import live_axis_while_hoisting as trial

    for axis, angle in (("trolley", "theta_1"), ("bridge", "phi, worse hook")):
        got = {k: trial(axis, k) for k in ("follow", "fixed", "unshaped")}
        cells = [f"{got['follow']:.2f}", f"{got['fixed']:.2f}", f"{got['unshaped']:.1f}"]
        table(f"live {axis} held while hoisting 1.5 -> 0.9 m ({angle} p-p, deg)",
              ["follow", "fixed at 1.5 m", "unshaped"], [cells])  # fmt: skip
        value = f"{got['follow']:.2f} / {got['fixed']:.2f} / {got['unshaped']:.1f} deg"
        if axis == "trolley":
            readme_row("live trolley held while hoisting 1.5 -> 0.9 m: swing p-p follow / "
                       "fixed ZV / unshaped", value)  # fmt: skip
        else:
            readme_row("live bridge held while hoisting 1.5 -> 0.9 m: swing p-p follow / "
                       "fixed convolved ZV / unshaped", value)  # fmt: skip
