"""Obstacle course, collisions, the trial state machine, storage, statistics, the bot."""

import csv
import io
import json
import subprocess
import sys
import warnings

import numpy as np
import pytest
from scipy import stats as sst

with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    from fastapi.testclient import TestClient

from app.api import create_app
from app.infra.storage import Store
from app.live.runtime import Runtime
from app.study.collision import crane_hits_box, segment_hits_box, sphere_hits_box, triangle_hits_box
from app.study.course import Box, Course, inside
from app.study.protocols import cbo, load_protocol, mbo, pmbt, study_config
from app.study.runner import run_study
from app.study.stats import one_way_anova, paired_tests, study_statistics
from app.study.trials import TrialMonitor, TrialSpec

UNIT = Box(0, 1, 0, 1, 0, 1)


# -- collision geometry against hand-made cases -------------------------------------------
@pytest.mark.parametrize(
    "tri,hit",
    [
        ([[0.5, 0.5, 0.5], [0.6, 0.5, 0.5], [0.5, 0.6, 0.5]], True),  # inside
        ([[2, 0, 0], [3, 0, 0], [2, 1, 0]], False),  # beside
        ([[-1, 0.5, 0.5], [2, 0.5, 0.5], [0.5, 0.5, 3]], True),  # pierces through, no vertex inside
        ([[-1, -1, 2], [3, -1, 2], [-1, 3, 2]], False),  # a big triangle above the box
        ([[-1, -1, 1.0], [3, -1, 1.0], [-1, 3, 1.0]], True),  # touching the top face
        ([[1.2, -0.5, 0.5], [2.5, 1.0, 0.5], [1.2, 1.0, 0.5]], False),  # near the edge, outside
        ([[0.9, -0.5, 0.5], [2.5, 1.0, 0.5], [0.9, 1.0, 0.5]], True),  # overlaps one edge
        (
            [[1.5, 0.5, -0.5], [0.5, 1.5, -0.5], [0.5, 1.5, 1.5]],
            True,
        ),  # a vertical slab on x + y = 2: grazes the box edge
    ],
)
def test_triangle_box(tri, hit):
    assert triangle_hits_box(np.array(tri, float), UNIT) is hit


def test_triangle_diagonal_near_miss():
    # plane x + y = 2.1 stays outside the unit box (its corner has x + y = 2)
    tri = np.array([[2.1, 0.0, -5], [0.0, 2.1, -5], [1.05, 1.05, 5]])
    assert triangle_hits_box(tri, UNIT) is False
    tri[:, :2] -= 0.2  # now x + y = 1.9: it clips the corner
    assert triangle_hits_box(tri, UNIT) is True


def test_segment_and_sphere_box():
    assert segment_hits_box(np.array([-1, 0.5, 0.5]), np.array([2, 0.5, 0.5]), UNIT)
    assert not segment_hits_box(np.array([-1, 1.5, 0.5]), np.array([2, 1.5, 0.5]), UNIT)
    assert not segment_hits_box(np.array([-1, -1, 0.5]), np.array([-0.1, 2, 0.5]), UNIT)
    assert segment_hits_box(np.array([0.5, 0.5, 3]), np.array([0.5, 0.5, 0.9]), UNIT)
    assert sphere_hits_box(np.array([1.05, 0.5, 0.5]), 0.06, UNIT)
    assert not sphere_hits_box(np.array([1.05, 1.05, 1.05]), 0.06, UNIT)  # corner: 0.0866 away
    assert sphere_hits_box(np.array([1.04, 1.04, 1.04]), 0.07, UNIT)  # 0.069 away


def test_cable_alone_can_collide():
    plate = [np.array([5, 5, 0.5]), np.array([6, 5, 0.5]), np.array([6, 5, 0.2])]
    hooks = [np.array([0.5, 0.5, 1.5])]
    tops = [np.array([0.5, 0.5, 3.0])]
    assert not crane_hits_box(plate, hooks, tops, Box(0, 1, 0, 1, 0, 1.0))
    assert crane_hits_box(plate, hooks, tops, Box(0, 1, 0, 1, 2.0, 2.5))  # the cable passes


def test_course_geometry():
    c = Course(leg_y=1.2)
    posts = c.posts(1.6)
    gap = posts[1].y0 - posts[0].y1
    assert gap == pytest.approx(3.5)  # SD_obs
    assert posts[0].y1 + posts[1].y0 == pytest.approx(2 * (3.0 + 1.2))  # centred on the leg
    assert posts[0].x0 + posts[0].x1 == pytest.approx(2 * (2.0 + 0.8))  # halfway
    t = c.target(1.6)  # at the end of the L
    assert inside((3.6, 4.2 + 1.3), t) and inside((3.6, 4.2 - 1.3), t)
    assert not inside((3.6 + 0.2, 4.2), t) and not inside((3.6, 4.2 + 1.5), t)
    with pytest.raises(ValueError):
        Course(settle_s=0)
    with pytest.raises(ValueError, match="unresolved"):
        Course().posts(1.0)
    assert Course.from_dict(json.loads(json.dumps(c.to_dict()))) == c


# -- the state machine and the completion rule ---------------------------------------------
def new_trial(tmp_path=None, distance=1.0, shaped=True, mode="hold"):
    rt = Runtime(study_config(), rate_hz=500)
    rt.set_shaper("bridge", None, None, shaped)
    rt.set_pendant_mode(mode)
    rt.set_steps(step_x=distance)
    store = Store(tmp_path) if tmp_path else None
    return rt, TrialMonitor(
        rt, Course(), TrialSpec(distance, shaped), participant="p1", store=store
    )


def test_ready_until_first_motion_then_completion_rule():
    rt, mon = new_trial(mode="step")
    for _ in range(50):
        rt.advance(0.02)
        assert mon.update() == "ready"  # nobody touched anything
    rt.press("bridge", 1, source="test", hold_s=60)  # one fixed step of exactly 1.0 m
    while mon.update() in ("ready", "running") and rt.sim_time < 60:
        rt.advance(0.02)
    assert mon.state == "done"
    r = mon.result
    # completion: entry of both marks into the target, measured from first motion, and
    # the crane was at rest inside for the settle time after it
    assert 0 < r["completion_time_s"] < rt.sim_time - mon.t_start - Course().settle_s + 0.05
    assert r["button_pushes"] == 1 and r["collisions"] == 0
    xs = [m[0] for m in mon.marks()]
    assert all(inside(m, mon.target) for m in mon.marks()) and np.ptp(xs) < 0.3


def test_marks_leaving_target_restart_the_settle_clock():
    rt, mon = new_trial(mode="step", shaped=False)
    rt.press("bridge", 1, source="test", hold_s=60)
    entries = 0
    was_in = False
    while mon.update() in ("ready", "running") and rt.sim_time < 120:
        rt.advance(0.02)
        now_in = mon.t_in is not None
        entries += now_in and not was_in
        was_in = now_in
    assert mon.state == "done"
    assert entries > 1  # unshaped: the swinging marks went in and out before settling


def test_abort_and_restart_marks_open_trial_aborted(tmp_path):
    rt, mon = new_trial(tmp_path)
    rt.press("bridge", 1, source="test", hold_s=60)
    rt.advance(0.5)
    mon.update()
    assert mon.state == "running"
    store = mon.store
    assert store.trials()[0]["status"] == "running"  # in the file from its start
    # a new app on the same data directory, while the trial's process still runs,
    # leaves it running (the killed-process test below has the dead owner's case)
    with TestClient(create_app(Runtime(), store=Store(tmp_path))) as c:
        t = c.get("/api/trials").json()["trials"][0]
    assert t["status"] == "running"
    # an explicit abort records the reason and the events so far
    rt2, mon2 = new_trial(tmp_path)
    rt2.press("bridge", 1, source="test", hold_s=60)
    rt2.advance(0.3)
    mon2.update()
    mon2.abort("experimenter stopped it")
    rows = Store(tmp_path).trials()
    assert (
        rows[-1]["status"] == "aborted"
        and rows[-1]["details"]["reason"] == "experimenter stopped it"
    )
    assert mon2.update() == "aborted"  # terminal
    assert any(e["action"] == "press" for e in Store(tmp_path).events(rows[-1]["id"]))


def test_collision_counted_once_per_episode():
    rt, mon = new_trial(mode="hold")
    # an obstacle right in the payload's path, low enough for the plate to strike
    x = rt.payload_state()[0] + 0.8
    mon.posts = [Box(x, x + 0.2, 3.0, 5.5, 0.0, 2.5)]
    rt.press("bridge", 1, source="test", hold_s=60)
    for _ in range(300):
        rt.advance(0.02)
        mon.update()
    assert mon.collisions == 1  # one long contact, not one per step
    assert any(e.action == "collision" for e in rt.pendant_log())


# -- statistics against scipy on known data -------------------------------------------------
def test_anova_matches_scipy():
    rng = np.random.default_rng(3)
    groups = [rng.normal(35, 8, 60).tolist(), rng.normal(18, 5, 60).tolist()]
    mine = one_way_anova(groups)
    ref = sst.f_oneway(*groups)
    assert mine["F"] == pytest.approx(ref.statistic, rel=1e-10)
    assert mine["p"] == pytest.approx(ref.pvalue, rel=1e-8)
    assert mine["df"] == [1, 118]
    three = [[1, 2, 3, 4.0], [2, 4, 6, 8.0], [5, 5, 6, 7.0]]
    assert one_way_anova(three)["F"] == pytest.approx(sst.f_oneway(*three).statistic, rel=1e-12)


def test_paired_tests_match_scipy():
    a = [35.0, 31.2, 40.1, 28.3, 33.3, 37.9]
    b = [18.2, 19.0, 17.5, 16.1, 21.0, 18.8]
    mine = paired_tests(a, b)
    ref = sst.ttest_rel(a, b)
    assert mine["t"] == pytest.approx(ref.statistic, rel=1e-12)
    assert mine["p_t"] == pytest.approx(ref.pvalue, rel=1e-10)
    assert mine["wilcoxon_p"] == pytest.approx(sst.wilcoxon(a, b).pvalue)
    d = np.subtract(a, b)
    assert mine["cohens_dz"] == pytest.approx(d.mean() / d.std(ddof=1))


def test_study_statistics_from_rows():
    rows = [
        {
            "status": "done",
            "practice": 0,
            "participant_id": f"p{i % 3}",
            "setting": s,
            "completion_time_s": t,
            "button_pushes": n,
            "collisions": 0,
        }
        for i, (s, t, n) in enumerate(
            [
                ("unshaped", 30, 5),
                ("shaped", 15, 2),
                ("unshaped", 40, 7),
                ("shaped", 20, 3),
                ("unshaped", 35, 6),
                ("shaped", 17, 2),
            ]
        )
    ]
    st = study_statistics(rows)
    assert st["conditions"]["unshaped"]["completion_time_s"]["mean"] == pytest.approx(35)
    assert st["conditions"]["shaped"]["completion_time_s"]["sd"] == pytest.approx(
        np.std([15, 20, 17], ddof=1)
    )
    assert st["completion_time_reduction"] == pytest.approx(1 - (52 / 3) / 35)


# -- protocols ------------------------------------------------------------------------------
def test_protocols_as_data(tmp_path):
    m = mbo()
    assert [t["distance"] for t in m.trials[::2]] == [1.1, 1.2, 1.3, 1.4]
    assert [t["shaped"] for t in m.trials[:2]] == [False, True]  # unshaped, then shaped
    assert len(pmbt().trials) == 18
    f = tmp_path / "p.json"
    f.write_text(
        json.dumps(
            {"name": "mine", "pendant_mode": "hold", "trials": [{"distance": 1.0, "shaped": True}]}
        )
    )
    assert load_protocol(str(f)).trials[0]["distance"] == 1.0
    f.write_text(json.dumps({"name": "bad", "pendant_mode": "fly", "trials": []}))
    with pytest.raises(ValueError, match="pendant_mode"):
        load_protocol(str(f))


# -- the bot, storage and export --------------------------------------------------------------
def test_short_bot_study_completes_and_stores_every_trial(tmp_path):
    proto = load_protocol("cbo", seed=2)
    proto.draw = {**proto.draw, "per_participant": 2}
    store = Store(tmp_path)
    proto.practice_s = 0.5  # shorter than any trial: one practice trial per setting
    out = run_study(proto, participants=1, seed=2, store=store)
    rows = store.trials(out["study_id"])
    assert len(rows) == 2 + 4  # a practice trial unshaped and one shaped, four recorded
    assert [r["setting"] for r in rows[:2]] == ["unshaped", "shaped"] and rows[0]["practice"]
    assert all(r["status"] == "done" for r in rows)
    assert all(r["completion_time_s"] > 0 and r["button_pushes"] >= 1 for r in rows)
    assert all(store.events(r["id"]) for r in rows)  # every trial's event log is there
    assert out["completed"] == 4


def test_api_and_csv_export_round_trip(tmp_path):
    proto = load_protocol("mbo")
    proto.trials = proto.trials[:2]
    proto.practice_s = 0.0  # no practice: the two trials alone
    store = Store(tmp_path)
    out = run_study(proto, participants=1, seed=0, store=store)
    with TestClient(create_app(Runtime(), store=Store(tmp_path))) as c:
        api = c.get("/api/trials", params={"study": out["study_id"]}).json()["trials"]
        text = c.get("/api/export/trials.csv", params={"study": out["study_id"]}).text
        ev_text = c.get("/api/export/events.csv").text
        st = c.get(f"/api/studies/{out['study_id']}/stats").json()
        assert c.get("/api/studies/999/stats").status_code == 404
    rows = list(csv.DictReader(io.StringIO(text)))
    assert len(rows) == len(api) == 2
    for r, a in zip(rows, api):
        assert int(r["id"]) == a["id"] and float(r["completion_time_s"]) == pytest.approx(
            a["completion_time_s"]
        )
        assert json.loads(r["details"])["per_button"] == a["details"]["per_button"]
    evs = list(csv.DictReader(io.StringIO(ev_text)))
    assert {e["action"] for e in evs} >= {"step"}  # fixed-step pushes, logged per trial
    assert st["completed"] == 2
    # the CLI writes the same CSV
    f = tmp_path / "t.csv"
    p = subprocess.run(
        [
            sys.executable,
            "-m",
            "app.cli",
            "study",
            "export",
            "--trials",
            str(f),
            "--data-dir",
            str(tmp_path),
        ],
        capture_output=True,
        text=True,
    )
    assert p.returncode == 0, p.stderr
    assert list(csv.DictReader(f.open())) == rows


def study_cmd(*args: str) -> list[str]:
    """The `dualhoist study run` command line for a bot run."""
    return [sys.executable, "-m", "app.cli", "study", "run", "--bot", *args]


def test_study_cli_json_contract(tmp_path):
    p = subprocess.run(
        study_cmd(
            "--protocol",
            "mbo",
            "--participants",
            "1",
            "--seed",
            "3",
            "--practice-s",
            "0.5",
            "--json",
            "--data-dir",
            str(tmp_path),
        ),
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    assert out["trials"] == 2 + 8  # a practice trial per setting (0.5 s is under one trial)
    assert (out["practice_trials"], out["recorded"]) == (2, 8)
    for cond in ("shaped", "unshaped"):
        for k in ("completion_time_s", "button_pushes", "collisions"):
            assert set(out["conditions"][cond][k]) >= {"mean", "sd"}
    assert set(out["anova"]) >= {"F", "p"}
    assert "trials" in p.stderr  # the progress bar
    bad = subprocess.run(
        [sys.executable, "-m", "app.cli", "study", "run", "--protocol", "nope", "--bot"],
        capture_output=True,
        text=True,
    )
    assert bad.returncode == 2 and bad.stderr.count("\n") == 1


def test_mbo_runs_unshaped_then_shaped_and_counterbalances_on_request():
    plain = [[x.shaped for x in mbo().trial_list(i, 0) if not x.practice] for i in range(2)]
    assert plain[0] == plain[1] == [False, True] * 4  # as the thesis ran it
    m = mbo(counterbalance=True)
    first = [x.shaped for x in m.trial_list(0, 0) if not x.practice]
    second = [x.shaped for x in m.trial_list(1, 0) if not x.practice]
    assert first[:2] == [False, True] and second[:2] == [True, False]


def test_cbo_participants_draw_their_own_distances_and_orders():
    c = cbo()
    lists = [[(x.distance, x.shaped) for x in c.trial_list(i, 5) if not x.practice]
             for i in range(6)]  # fmt: skip
    for trials in lists:
        ds = sorted({d for d, _ in trials})
        assert len(trials) == 8 and len(ds) == 4  # four distances, both settings each
        assert all(d in [round(1.0 + 0.1 * k, 1) for k in range(11)] for d in ds)
        assert sorted(trials) == sorted((d, s) for d in ds for s in (False, True))
    assert len({tuple(sorted({d for d, _ in t})) for t in lists}) > 1  # sets differ
    assert len({tuple(t) for t in lists}) == 6  # and so do the orders
    again = [(x.distance, x.shaped) for x in c.trial_list(3, 5) if not x.practice]
    assert again == lists[3]  # the seed decides
    other = [(x.distance, x.shaped) for x in c.trial_list(3, 6) if not x.practice]
    assert other != lists[3]


def test_pmbt_distances_sit_at_each_mass_residual_extremes():
    """The test's own residual curve: unshaped bridge moves on each mass's study crane,
    peak-to-peak hook swing after the move, on the protocol's grid."""
    from plant import simulate_move

    rows = pmbt().trials
    ds = np.round(np.arange(0.8, 2.0 + 1e-9, 0.05), 3)
    for mass in (7.0, 35.0, 70.0):
        c = study_config(mass)
        curve = []
        for d in ds:
            r = simulate_move(c, bridge=float(d), duration=30.0).residual_pp_m
            curve.append(max(r["hook1"]["total"], r["hook2"]["total"]))
        curve = np.array(curve)
        chosen = sorted({t["distance"] for t in rows if t["payload_mass"] == mass})
        assert ds[np.argmax(curve)] in chosen and ds[np.argmin(curve)] in chosen
        (mid,) = set(chosen) - {ds[np.argmax(curve)], ds[np.argmin(curve)]}
        r_mid = curve[list(ds).index(mid)]
        assert curve.min() < r_mid < curve.max()
        assert abs(r_mid - 0.5 * (curve.max() + curve.min())) <= 0.5 * np.ptp(curve) * 0.2


def test_killed_process_loses_no_finished_trial(tmp_path):
    import os
    import signal
    import sqlite3
    import time

    proc = subprocess.Popen(
        study_cmd("--protocol", "mbo", "--participants", "3", "--data-dir", str(tmp_path)),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    # Stop the process (SIGSTOP) and look: kill it only when it is caught mid-trial with at
    # least two trials finished, so the test does not depend on where the kill lands.
    deadline = time.time() + 120
    done = []
    while time.time() < deadline:
        if (tmp_path / "dualhoist.sqlite3").exists():
            os.kill(proc.pid, signal.SIGSTOP)
            try:
                rows = Store(tmp_path).trials()
            except sqlite3.OperationalError:  # stopped inside a commit: look again later
                os.kill(proc.pid, signal.SIGCONT)
                time.sleep(0.05)
                continue
            done = [t for t in rows if t["status"] == "done"]
            if len(done) >= 2 and any(t["status"] == "running" for t in rows):
                break
            os.kill(proc.pid, signal.SIGCONT)
        time.sleep(0.05)
    os.kill(proc.pid, signal.SIGKILL)  # no shutdown, no cleanup
    proc.wait()
    assert len(done) >= 2
    store = Store(tmp_path)  # any command that opens the store cleans up after the kill
    rows = store.trials()
    kept = {t["id"] for t in rows if t["status"] == "done"}
    assert {t["id"] for t in done} <= kept  # every trial finished before the kill is there
    assert all(t["status"] in ("done", "aborted") for t in rows)
    assert store.aborted_at_open == sum(t["status"] == "aborted" for t in rows) >= 1
    assert all(t["details"]["reason"] == "its process stopped mid-trial"
               for t in rows if t["status"] == "aborted")  # fmt: skip
    for t in rows:
        if t["status"] == "done":
            assert t["completion_time_s"] > 0 and store.events(t["id"])


def test_opening_the_store_leaves_a_live_process_trial_running(tmp_path):
    # this process owns the trial: another open (a report, a second command) must not
    # abort it; a trial whose owner pid is gone is aborted by the same open
    import os

    a = Store(tmp_path)
    row = {"study_id": None, "participant_id": "p1", "number": 1, "practice": 0,
           "status": "running", "started": 0.0, "setting": "shaped", "pendant_mode": "hold",
           "distance_m": 1.0, "payload_mass": 7.0}  # fmt: skip
    mine = a.start_trial(row)
    dead = a.start_trial(row)
    gone = subprocess.Popen([sys.executable, "-c", "pass"])
    gone.wait()  # a pid that no longer runs
    import sqlite3

    with sqlite3.connect(a.path) as db:  # as another process would have written it
        db.execute("UPDATE trials SET owner=? WHERE id=?", (f"{gone.pid}:1", dead))
    b = Store(tmp_path)
    status = {t["id"]: t["status"] for t in b.trials()}
    assert status == {mine: "running", dead: "aborted"} and b.aborted_at_open == 1
    assert os.getpid() == int(b.trials()[0]["owner"].split(":")[0])


def test_csv_export_escapes_formula_cells_and_keeps_numbers(tmp_path):
    # OWASP CSV injection: a cell that starts with = + - @ is text, not a formula
    store = Store(tmp_path)
    evil = ['=HYPERLINK("http://x.example","click")', "+1+cmd|' /C calc'!A0", "-2+3", "@SUM(A1)"]
    for i, pid in enumerate(evil):
        store.start_trial({"study_id": None, "participant_id": pid, "number": i + 1,
                           "practice": 0, "status": "running", "started": 0.0,
                           "setting": "shaped", "pendant_mode": "hold", "distance_m": -1.5,
                           "payload_mass": 7.0})  # fmt: skip
    with TestClient(create_app(Runtime(), store=store)) as c:
        text = c.get("/api/export/trials.csv").text
    rows = list(csv.DictReader(io.StringIO(text)))
    assert [r["participant_id"] for r in rows] == ["'" + p for p in evil]
    assert all(r["distance_m"] == "-1.5" for r in rows)  # a negative number stays a number


def test_a_measure_without_variance_gives_an_undefined_test():
    from app.study.stats import one_way_anova, paired_tests

    same = one_way_anova([[1, 1, 1], [1, 1, 1]])
    assert same["F"] is None and same["p"] is None and "no variance" in same["undefined"]
    within = one_way_anova([[1, 1, 1], [2, 2, 2]])  # means differ, nothing varies inside
    assert within["p"] is None and "within" in within["undefined"]
    flat = paired_tests([3, 4, 5], [2, 3, 4])  # every pair differs by exactly 1
    assert flat["t"] is None and "same amount" in flat["undefined"]
    rows = [{"status": "done", "practice": 0, "setting": s, "participant_id": p,
             "distance_m": 1.0, "completion_time_s": 10.0 + (s == "unshaped"),
             "button_pushes": 1, "collisions": 0}
            for p in ("a", "b") for s in ("unshaped", "shaped")]  # fmt: skip
    stats = study_statistics(rows)
    assert stats["anova_button_pushes"]["p"] is None and stats["anova_button_pushes"]["undefined"]
    assert stats["mixed_model_button_pushes"]["effect"] is None


def test_mixed_model_fixed_effect_matches_the_closed_form():
    """One trial per condition per participant, participants far apart: REML's shaping
    effect is the mean paired difference and its standard error the paired one,
    sd(d) / sqrt(n) (random-intercept model, balanced design)."""
    from app.study.stats import mixed_model

    level = {"a": 20.0, "b": 31.0, "c": 44.0, "d": 27.0, "e": 38.0}
    diff = {"a": -9.0, "b": -12.5, "c": -7.0, "d": -10.0, "e": -14.0}
    rows = [{"participant_id": p, "setting": s,
             "completion_time_s": level[p] + (diff[p] if s == "shaped" else 0.0)}
            for p in level for s in ("unshaped", "shaped")]  # fmt: skip
    mm = mixed_model(rows)
    d = np.array(list(diff.values()))
    assert mm["effect"] == pytest.approx(d.mean(), rel=1e-6)
    assert mm["se"] == pytest.approx(d.std(ddof=1) / np.sqrt(d.size), rel=1e-3)
    assert mm["participant_var"] > 0 and mm["participants"] == 5


def test_mixed_model_of_participants_alike_is_ordinary_least_squares_and_says_so(recwarn):
    """Every participant has the same times in another order: no variance between them
    (the boundary), where the random-intercept model is ordinary least squares: the effect
    is the difference of the condition means and its standard error the pooled two-sample
    one, sqrt(s^2 (1/n_u + 1/n_s)). The default gradient fit fails there (a singular
    Hessian); the answer says how it was fitted, and no library warning reaches the user."""
    from app.study.stats import mixed_model

    u, s = [30.0, 40.0, 35.0, 45.0], [15.0, 18.0, 12.0, 20.0]
    rows = []
    for k, p in enumerate(("a", "b", "c")):
        for setting, ts in (("unshaped", u), ("shaped", s)):
            for t in np.roll(ts, k):
                rows.append({"participant_id": p, "setting": setting, "completion_time_s": t})
    mm = mixed_model(rows)
    yu, ys = np.tile(u, 3), np.tile(s, 3)
    ss = ((yu - yu.mean()) ** 2).sum() + ((ys - ys.mean()) ** 2).sum()
    pooled = ss / (yu.size + ys.size - 2)
    assert mm["effect"] == pytest.approx(ys.mean() - yu.mean(), rel=1e-6)
    assert mm["se"] == pytest.approx(np.sqrt(pooled * (1 / yu.size + 1 / ys.size)), rel=1e-4)
    assert mm["participant_var"] == pytest.approx(0.0, abs=1e-4)
    assert "Powell" in mm["note"]
    assert not [w for w in recwarn if "statsmodels" in str(w.filename)]
