"""The demo's exit rule (mission_manager.demo.verdict): each failure by itself, with its line."""

import pytest

from mission_manager.demo.verdict import HEALTH_LOST, RunFacts, failures, fleet_lost

GOOD = RunFacts(outcomes=((1, "the end of the plan was reached"),), imaged=1.0, min_imaged=0.999)


def test_a_good_run_exits_zero():
    assert failures(GOOD) == []
    # photo mode: overlaps at their settings, to float noise (the demo's photo scenario: 60.0 %)
    assert failures(RunFacts(overlaps=(("front", 0.756, 0.75), ("side", 0.5999999999999971, 0.6)))) == []
    assert failures(RunFacts()) == []  # nothing known, nothing failed


@pytest.mark.parametrize(
    ("facts", "line"),
    [
        (RunFacts(timed_out_after=1800.4), "timed out after 1800 s"),
        (RunFacts(dead=("mode_supervisor",)), "process(es) ['mode_supervisor'] exited early"),
        (RunFacts(lost="the whole fleet is lost (x)"), "the whole fleet is lost"),
        (RunFacts(outcomes=((1, "done"), (2, "aborted: cancelled"))), "ended with outcome 2: aborted: cancelled"),
        (RunFacts(refly_asked=True, refly={"accepted": False, "message": "busy"}), "plan_refly refused: busy"),
        (RunFacts(imaged=0.99894, min_imaged=0.999), "imaged 99.894 % < demo.min_imaged = 99.9 %"),
        (RunFacts(no_fly_entries=3, first_no_fly_entry=[2, 10.0, 1.0, 2.0]), "3 pose(s) inside a no-fly hole"),
        (RunFacts(continuity_violations=((4, 3.2, 1.1, 77.0),)), "UAV 4 3.20 m > 1.10 m at t = 77.00 s"),
        (RunFacts(overlaps=(("front", 0.7322, 0.75), ("side", 0.6, 0.6))), "front overlap 73.22 % < the setting 75 %"),
        (RunFacts(overlaps=(("front", 0.8, 0.75), ("side", None, 0.6))), "side overlap none measured"),
    ],
)
def test_each_rule_fails_the_run_by_itself(facts, line):
    out = failures(facts)
    assert len(out) == 1 and line in out[0], out


def test_a_refused_refly_with_no_gap_is_no_failure():
    assert failures(RunFacts(refly_asked=True, refly={"accepted": False, "message": "no gap to fly"})) == []
    assert failures(RunFacts(refly_asked=False, refly={"accepted": False, "message": "busy"})) == []


def test_the_whole_fleet_lost_only_when_every_uav_is_lost_in_closed_loop():
    lost = [HEALTH_LOST] * 3
    assert "UAV 2: last pose 72.0 s old" in fleet_lost(True, lost, ["a", "last pose 72.0 s old", ""])
    assert fleet_lost(False, lost, ["", "", ""]) is None  # open loop: no pose was ever expected
    assert fleet_lost(True, [HEALTH_LOST, 0, HEALTH_LOST], ["", "", ""]) is None  # one flies on
    assert fleet_lost(True, [], []) is None
