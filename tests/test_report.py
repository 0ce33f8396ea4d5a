"""`dualhoist report --quick` writes every figure and CSV."""

import csv

import numpy as np
import pytest

from plant import axis_modes, nominal

FILES = ["residual_vs_distance", "l_shaped", "modal_coupling", "modes_vs_parameters", "mode_shapes",
         "residual_while_hoisting", "sweep_time"]  # fmt: skip


@pytest.fixture
def quick(report_quick):
    """The run's one `dualhoist report --quick` (tests/conftest.py)."""
    return report_quick


def test_report_quick_writes_everything(quick):
    tmp_path, p = quick
    for name in FILES:
        assert (tmp_path / f"{name}.png").read_bytes()[:4] == b"\x89PNG"
        rows = list(csv.DictReader((tmp_path / f"{name}.csv").open()))
        assert rows, name
    # every figure as vector graphics too, and its data: an SVG and a CSV beside each PNG
    for png in tmp_path.glob("*.png"):
        assert (tmp_path / f"{png.stem}.svg").read_text().lstrip().startswith("<?xml"), png
        assert list(csv.DictReader((tmp_path / f"{png.stem}.csv").open())), png
    # report.pdf: one page per section of the document
    import re

    sections = [ln for ln in (tmp_path / "summary.md").read_text().splitlines()
                if ln.startswith("## ")]  # fmt: skip
    pdf = (tmp_path / "report.pdf").read_bytes()
    assert pdf[:5] == b"%PDF-" and len(sections) >= 10
    assert len(re.findall(rb"/Type\s*/Page[^s]", pdf)) == len(sections)
    assert "## Mode shapes" in (tmp_path / "summary.md").read_text()
    # the mass sweep's modal frequencies at 5 kg differ from those at 100 kg, and the trolley
    # pendulum is absent from the bridge sweep; identification lands within 1 % where it ran
    rows = list(csv.DictReader((tmp_path / "modes_vs_parameters.csv").open()))
    mass = [r for r in rows if r["parameter"] == "payload_mass"]
    lo, hi = (min(float(r["value"]) for r in mass), max(float(r["value"]) for r in mass))
    at = lambda v: sorted(float(r["modal_hz"]) for r in mass if float(r["value"]) == v)  # noqa: E731
    assert lo <= 5 and hi >= 100 and max(abs(a - b) for a, b in zip(at(lo), at(hi))) > 1e-3
    ident = [r for r in rows if r["identified_hz"]]
    assert ident
    for r in ident:
        assert float(r["identified_hz"]) == pytest.approx(float(r["modal_hz"]), rel=0.01)
    # per-impulse amplitudes from the SMA runs vs the linear model's step response
    amps = [(r[f"identified_hook{h}_per_impulse_deg"], r[f"model_hook{h}_per_impulse_deg"])
            for r in ident for h in (1, 2)]  # fmt: skip
    checked = [(float(i), float(m)) for i, m in amps if i and float(m) > 0.05]
    assert len(checked) >= 20
    for got, model in checked:
        assert got == pytest.approx(model, rel=0.05)
    # the damped model dissipates: every bridge mode has a positive damping ratio
    assert all(float(r["damped_zeta"]) > 0 for r in rows)
    f = [float(r["modal_hz"]) for r in rows]
    assert min(abs(x - np.sqrt(9.81 / 1.5) / (2 * np.pi)) for x in f) > 1e-3
    assert "modes vs parameters" in p.stderr  # progress bars
    assert (tmp_path / "hoisting_schedule.png").read_bytes()[:4] == b"\x89PNG"
    # moves while hoisting: with no hoisting (final = start) follow is the fixed ZV, so
    # both leave the same; the unshaped move leaves what a move without hoist_to leaves
    from plant import simulate_move

    hoisting = list(csv.DictReader((tmp_path / "residual_while_hoisting.csv").open()))
    assert {r["axis"] for r in hoisting} == {"bridge", "trolley"}
    for r in hoisting:
        if float(r["final_cable_m"]) == 1.5:
            assert float(r["follow_m"]) == pytest.approx(float(r["fixed_zv_m"]), rel=1e-9)
            d = 1.2 if r["axis"] == "bridge" else 1.0
            plain = simulate_move(nominal(), duration=30.0, **{r["axis"]: d}).residual_pp_m
            top = max(plain[h]["total"] for h in ("hook1", "hook2"))
            assert float(r["unshaped_m"]) == pytest.approx(top, rel=1e-9)


def rows_of(path, **match):
    return [r for r in csv.DictReader(path.open())
            if all(r[k] == str(v) for k, v in match.items())]  # fmt: skip


def test_the_twist_mode_is_not_excited_by_a_rectangle(quick):
    """R_W = 1: the centre of mass sits midway between the hooks, so a bridge push is
    symmetric about the payload's middle and cannot excite the antisymmetric twist."""
    out, _ = quick
    rows = rows_of(out / "modes_vs_parameters.csv", parameter="width_ratio", value="1.0")
    assert {r["mode"] for r in rows} == {"swing", "twist", "roll"}
    for r in rows:
        per_impulse = [float(r[f"model_hook{h}_per_impulse_deg"]) for h in (1, 2)]
        if r["mode"] == "twist":
            assert max(per_impulse) < 1e-6
        else:
            assert min(per_impulse) > 0.1  # swing and roll are excited on both hooks


def test_mode_names_stay_attached_to_their_shapes_across_the_sweeps(quick):
    """Each named mode's shape, from a modal analysis of its own at each sweep point,
    correlates best with the previous point's mode of the same name."""
    from app.report.modes import _config
    from plant.mode_names import shape_vector

    out, _ = quick
    rows = list(csv.DictReader((out / "modes_vs_parameters.csv").open()))
    for param, mass in {(r["parameter"], r["mass_kg"]) for r in rows}:
        values = sorted({float(r["value"]) for r in rows
                         if r["parameter"] == param and r["mass_kg"] == mass})  # fmt: skip
        previous = None
        for v in values:
            c = _config(param, float(mass), v)
            shapes = {}
            for r in rows:
                if r["parameter"] == param and r["mass_kg"] == mass and float(r["value"]) == v:
                    m = min(axis_modes(c, "bridge"),
                            key=lambda m: abs(m.frequency_hz - float(r["modal_hz"])))  # fmt: skip
                    shapes[r["mode"]] = shape_vector(m.shape)
            assert len(shapes) == 3, (param, mass, v)
            if previous is not None:
                for name, vec in shapes.items():
                    corr = {n: abs(float(p @ vec)) for n, p in previous.items()}
                    assert max(corr, key=corr.get) == name, (param, mass, v, name, corr)
            previous = shapes


def test_shaped_l_shaped_moves_leave_under_5_mm_everywhere(quick):
    out, _ = quick
    rows = list(csv.DictReader((out / "l_shaped.csv").open()))
    shaped = [r for r in rows if r["setting"] == "shaped"]
    unshaped = [r for r in rows if r["setting"] == "unshaped"]
    assert len(shaped) == len(unshaped) >= 40 and all("si" in r["shaper"] for r in shaped)
    assert {r["shaper"] for r in unshaped} == {"none"}
    for r in shaped:
        assert max(float(r["hook1_ra_total_m"]), float(r["hook2_ra_total_m"])) < 0.005, r
    # the unshaped grid's mean is the thesis' half a metre (0.49 / 0.55 m p-p)
    for h, thesis in (("hook1", 0.49), ("hook2", 0.55)):
        mean = np.mean([float(r[f"{h}_ra_total_m"]) for r in unshaped])
        assert mean == pytest.approx(thesis, rel=0.1)


def test_the_70_kg_residual_differs_from_7_kg_as_the_linear_model_predicts(quick):
    """Unshaped bridge moves: each mode's hook swing is its per-step amplitude (modal
    analysis) times the BCB's four steps summed as phasors at its frequency; a long
    record's p-p is twice the sum over the modes, times the cable length."""
    from plant import modes, step_amplitudes
    from plant.moves import bcb_steps

    out, _ = quick

    def linear_pp(mass: float, d: float) -> float:
        c = nominal().replace(payload_mass=mass)
        lim = c.limits
        times, jumps = bcb_steps(d, lim.max_accel, lim.max_velocity)
        per_step = step_amplitudes(c, "bridge")[:, 1]  # hook 2, rad per step of max_accel
        total = 0.0
        for a, m in zip(per_step, modes(c)):
            w = 2 * np.pi * m.frequency_hz
            total += a * abs(np.sum(jumps / lim.max_accel * np.exp(1j * w * times)))
        return 2 * c.cable_length_2 * total

    rows = rows_of(out / "residual_vs_distance.csv", axis="bridge", damping="undamped",
                   setting="unshaped")  # fmt: skip
    got = {(float(r["payload_mass"]), float(r["distance_m"])): float(r["hook2_pp_m"])
           for r in rows}  # fmt: skip
    checked = 0
    for d in sorted({k[1] for k in got}):
        if linear_pp(7.0, d) < 0.2:
            continue  # near a distance that cancels the swing: a ratio of small numbers
        predicted = linear_pp(70.0, d) / linear_pp(7.0, d)
        assert got[(70.0, d)] / got[(7.0, d)] == pytest.approx(predicted, rel=0.1), d
        checked += 1
    assert checked >= 2


def test_the_sweep_time_figure_scales_as_iso_7626_rates_do(quick):
    """Fig. 1.6: the swept-sine time over 0.3-1.5 Hz. At 0.3 Hz and zeta 0.01 the linear
    rate is 54 (0.3 * 0.02)^2 = 0.001944 Hz/min, so 1.2 Hz takes 617.3 min, and the
    logarithmic rate 77.6 * 0.3 * 0.02^2 = 0.009312 octaves/min over log2(5) octaves
    takes 249.3 min; both times fall as 1/zeta^2, linear as 1/f_r^2, log as 1/f_r."""
    out, _ = quick
    rows = {(float(r["f_r_hz"]), float(r["zeta"])): (float(r["linear_min"]), float(r["log_min"]))
            for r in csv.DictReader((out / "sweep_time.csv").open())}  # fmt: skip
    lin, log = rows[(0.3, 0.01)]
    assert lin == pytest.approx(1.2 / 0.001944, rel=1e-9)
    assert log == pytest.approx(np.log2(5) / 0.009312, rel=1e-9)
    lin_d, log_d = rows[(0.3, 0.02)]
    assert lin / lin_d == pytest.approx(4.0) and log / log_d == pytest.approx(4.0)
    lin_f, log_f = rows[(0.6, 0.01)]
    assert lin / lin_f == pytest.approx(4.0) and log / log_f == pytest.approx(2.0)
    assert (out / "sweep_time.png").read_bytes()[:4] == b"\x89PNG"


def test_the_fig_3_3_page_draws_the_thesis_trapezoids_at_400_and_the_half_bcb_at_200(quick):
    """Fig. 3.3 as the thesis draws it: trapezoids (v = 1 m/s, a = 1 m/s^2) of 1.0, 1.2
    and 1.4 m, and the 1/2 BCB (1 s at 1 m/s^2). Each curve in the page's CSV is the
    closed-form transform of its impulses, |1 - e^{iwt_a}| |1 - e^{iw(t_a + t_c)}| for a
    trapezoid (t_a = v / a = 1 s, t_c = d / v - t_a) and |1 - e^{iwt_a}| for the 1/2 BCB;
    the 1.0 m and 1.4 m trapezoids peak at 400 % and the 1/2 BCB at 200 % (within 1 %)."""
    tmp_path, _ = quick
    rows = list(csv.DictReader((tmp_path / "shaper_factors.csv").open()))
    f = np.array([float(r["f_hz"]) for r in rows])
    w = 2 * np.pi * f
    ta = 1.0
    for d in (1.0, 1.2, 1.4):
        tc = d / 1.0 - ta
        closed = 100 * np.abs(1 - np.exp(1j * w * ta)) * np.abs(1 - np.exp(1j * w * (ta + tc)))
        drawn = np.array([float(r[f"trapezoid_{d:g}_m_pct"]) for r in rows])
        np.testing.assert_allclose(drawn, closed, atol=1e-9)
        if d != 1.2:  # 1.2 m: the two sines never reach 1 together below 3 Hz (392 %)
            assert drawn.max() == pytest.approx(400.0, rel=0.01)
    half = np.array([float(r["1/2_BCB_pct"]) for r in rows])
    np.testing.assert_allclose(half, 100 * np.abs(1 - np.exp(1j * w * ta)), atol=1e-9)
    assert half.max() == pytest.approx(200.0, rel=0.01)
    assert (tmp_path / "shaper_factors.png").read_bytes()[:4] == b"\x89PNG"


def test_the_fig_4_10_page_is_drawn_over_the_trolley_distance(quick, tmp_path):
    """The thesis draws Fig. 4.10's RA_total against the trolley distance, one line per
    bridge distance: the report's own drawing of its l_shaped.csv, read back from the
    axes, has the trolley distances on x, one line for each bridge distance."""
    from app.report.moves import draw_l_shaped

    out, _ = quick
    rows = [[float(r["trolley_m"]), float(r["bridge_m"]), r["setting"], r["shaper"],
             float(r["hook1_ra_total_m"]), float(r["hook2_ra_total_m"])]
            for r in csv.DictReader((out / "l_shaped.csv").open())]  # fmt: skip
    trolley = sorted({r[0] for r in rows})
    drawn = draw_l_shaped(tmp_path / "l.png", rows, trolley, "si")
    assert drawn["xlabel"] == "trolley distance (m)"
    assert len(drawn["lines_x"]) == len({r[1] for r in rows})
    assert all(x == trolley for x in drawn["lines_x"])


def test_the_fig_4_1_page_is_the_thesis_0_4_m_trolley_move(quick):
    """Fig. 4.1: the 0.4 m trolley move, unshaped: the page's residual p-p is what
    simulate_move gives on the same move (run here again), and within 5 % of the
    thesis' 50 cm. The other thesis moves of the page are there with their figures."""
    from plant import simulate_move

    out, _ = quick
    rows = {r["case"]: r for r in csv.DictReader((out / "time_responses.csv").open())}
    fig41 = rows["trolley 0.4 m, unshaped"]
    assert fig41["figure"] == "Fig. 4.1"
    again = simulate_move(nominal(), trolley=0.4, duration=40.0).residual_pp_m
    for h in ("hook1", "hook2"):
        assert float(fig41[f"{h}_residual_pp_m"]) == pytest.approx(again[h]["total"], rel=1e-9)
        assert float(fig41[f"{h}_residual_pp_m"]) == pytest.approx(0.50, rel=0.05)
    assert rows["bridge 0.9 m, unshaped"]["figure"] == "Figs. 4.4-4.6"
    shaped = [k for k, r in rows.items() if r["figure"] == "Figs. 2.4, 2.5"]
    assert sorted(shaped) == sorted(
        [
            "bridge 0.4 m, unshaped",
            "bridge 0.4 m, ZV (swing)",
            "bridge 0.4 m, SMA 65 %",
            "bridge 0.4 m, SMA 100 %",
        ]
    )


def table_rows(out) -> dict[str, list[str]]:
    """The summary's thesis-beside-ours table: quantity -> its cells."""
    text = (out / "summary.md").read_text().split("## The thesis beside ours", 1)[1]
    rows = {}
    for line in text.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 6 and cells[0] not in ("quantity", "---"):
            rows[cells[0]] = cells
    return rows


def test_the_thesis_table_has_25_rows_and_five_of_them_hold_when_recomputed_here(quick):
    """At least 25 thesis numbers beside ours, each with a verdict at its tolerance (an
    experiment's row says a model cannot match it). Five recomputed here, each another
    way: the trolley mode as a 1.5 m pendulum, Fig. 4.1's and Figs. 4.4-4.6's moves
    simulated again, the trapezoid's peak from its transform, and a UM-ZV at 3f from its
    three phases."""
    from plant import simulate_move

    out, _ = quick
    rows = table_rows(out)
    assert len(rows) >= 25
    for cells in rows.values():
        assert cells[5].startswith(("ok (within", "differs (within", "experiment:")), cells
    ours = {q: float(c[3]) for q, c in rows.items() if c[3] != "-"}
    assert ours["trolley mode (Hz)"] == pytest.approx(np.sqrt(9.81 / 1.5) / (2 * np.pi),
                                                      rel=1e-3)  # fmt: skip
    pp = simulate_move(nominal(), trolley=0.4, duration=40.0).residual_pp_m["hook1"]["total"]
    assert ours["trolley 0.4 m move, residual p-p, hook 1 (m)"] == pytest.approx(pp, rel=1e-3)
    w = 2 * np.pi * np.linspace(0, 3, 30001)  # |1 - e^{iw}|^2 peaks at w = pi: 4
    assert ours["trapezoid, v = 1 m/s, a = 1 m/s^2, 1.0 m: peak shaper factor (%)"] == (
        pytest.approx(100 * np.max(np.abs(1 - np.exp(1j * w)) ** 2), rel=1e-3)
    )
    phases = 2 * np.pi * 3 * np.array([0.0, 1 / 6, 1 / 3])  # UM-ZV's times at 3f, in periods
    v3 = abs(np.sum(np.array([1.0, -1.0, 1.0]) * np.exp(1j * phases)))
    assert ours["UM-ZV at f: V at 3f (%)"] == pytest.approx(100 * v3, rel=1e-3)
    bridge = simulate_move(nominal(), bridge=0.9, duration=40.0).residual_pp_m
    for h in (1, 2):
        assert ours[f"bridge 0.9 m move, residual p-p, hook {h} (m)"] == pytest.approx(
            bridge[f"hook{h}"]["total"], rel=1e-3
        )
    assert rows["CBO study: completion time shaped (s)"][5].startswith("experiment:")
