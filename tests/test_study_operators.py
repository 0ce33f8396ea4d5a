"""The human-like operator model (issue 14): participants differ, they drive both legs of
the L, and the stored calibration is what its command gives from the same seed."""

import json

import numpy as np
import pytest

from app.live.runtime import Runtime
from app.study.bot import FIT_FILE, OperatorBot, Population, Traits
from app.study.calibrate import TARGETS, evaluate, objective
from app.study.course import Course
from app.study.protocols import study_config
from app.study.trials import TrialMonitor, TrialSpec


def test_participants_draw_their_own_traits_from_the_seed():
    pop = Population()
    a = [pop.draw(np.random.default_rng([3, i, 1])) for i in range(6)]
    b = [pop.draw(np.random.default_rng([3, i, 1])) for i in range(6)]
    assert a == b  # the seed decides
    assert len({t.reaction_s for t in a}) == 6 and len({t.sway_deg for t in a}) == 6
    assert all(0 <= t.lag_known <= 1 and t.reaction_s > 0 for t in a)
    with pytest.raises(ValueError, match="reaction_s"):
        Population(reaction_s=0.0)


def one_trial(traits: Traits, shaped: bool, distance: float = 1.5) -> tuple[dict, Runtime]:
    course = Course(leg_y=1.2)
    cfg = study_config().replace(start_x=course.start_x, start_y=course.start_y)
    rt = Runtime(cfg, rate_hz=200)
    for axis in ("bridge", "trolley"):
        rt.set_shaper(axis, None, None, shaped)
    mon = TrialMonitor(rt, course, TrialSpec(distance, shaped))
    return OperatorBot(traits, seed=1).run_trial(rt, mon), rt


def test_the_operator_drives_both_legs_into_the_target_between_the_posts():
    res, rt = one_trial(Traits(), shaped=True)
    assert res["status"] == "done" and res["collisions"] == 0
    per = res["details"]["per_button"]
    assert per.get("trolley+1", 0) >= 1 and per.get("bridge+1", 0) >= 1  # both legs
    x0, x1, y0, y1 = res["details"]["target"]
    assert all(x0 <= m[0] <= x1 and y0 <= m[1] <= y1 for m in rt.pose().marks)


def test_a_careless_operator_who_skips_the_trolley_leg_hits_a_post():
    """Both legs at once with a slow trolley start: the payload reaches the posts' line
    before it is across; the trial still ends, with the contact counted."""
    res, _ = one_trial(Traits(together=True, reaction_s=0.2), shaped=False, distance=1.0)
    assert res["collisions"] >= 1


def test_the_stored_calibration_is_what_its_command_gives():
    """Re-run the stored fit's point with its seed and participants: the same figures;
    and the stored fit is the best point its search tried."""
    fit = json.loads(FIT_FILE.read_text())
    prov = fit["provenance"]
    pop = Population.calibrated()
    assert pop.to_dict() == fit["population"]
    again = evaluate(pop, prov["seed"], prov["participants"])
    assert set(again["got"]) == set(fit["achieved"]) >= set(TARGETS)
    for k in again["got"]:
        assert again["got"][k] == pytest.approx(fit["achieved"][k], rel=1e-9)
    assert fit["objective"] == pytest.approx(objective(fit["achieved"]))
    assert fit["objective"] == min(t["objective"] for t in fit["tried"])


@pytest.mark.slow  # a 15-minute fidelity re-run: `make check`
def test_the_calibration_command_reproduces_its_stored_fit():
    """The whole search again, as stored (about 15 minutes on two cores): the same
    population, the same figures, the same points tried."""
    from app.study.calibrate import calibrate

    fit = json.loads(FIT_FILE.read_text())
    prov = fit["provenance"]
    again = calibrate(prov["seed"], prov["participants"], workers=2)
    assert again["population"] == fit["population"]
    assert again["achieved"] == pytest.approx(fit["achieved"], rel=1e-9)
    assert len(again["tried"]) == len(fit["tried"])


def test_calibrate_show_prints_the_stored_fit_and_a_bad_count_is_refused():
    """`--show` searches nothing: its JSON is the stored file, its text names the command
    that made it; a participant count out of range is one line on stderr and exit 2."""
    import subprocess
    import sys

    def cli(*a: str) -> subprocess.CompletedProcess:
        return subprocess.run([sys.executable, "-m", "app.cli", "study", "calibrate", *a],
                              capture_output=True, text=True, timeout=120)  # fmt: skip

    fit = json.loads(FIT_FILE.read_text())
    p = cli("--show", "--json")
    assert p.returncode == 0 and json.loads(p.stdout) == fit
    p = cli("--show")
    assert p.returncode == 0 and fit["provenance"]["command"] in p.stdout
    assert f"CBO {fit['achieved']['cbo_unshaped_s']:.1f} s" in p.stdout
    p = cli("--cbo-participants", "0", "--dry-run")
    assert p.returncode == 2 and len(p.stderr.strip().splitlines()) == 1
    assert "--cbo-participants" in p.stderr
