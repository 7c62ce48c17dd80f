"""ExecutionReport JSON round trip (property test) and its totals."""

import json

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tamp.execution.report import ActionRecord, CheckRecord, ExecutionReport, Failure, StepRecord

names = st.text("abcdefghij_0123456789", min_size=1, max_size=10)
secs = st.floats(0, 100, allow_nan=False)
steps = st.builds(StepRecord, st.sampled_from(["base", "transit", "gripper", "settle"]), names, secs,
                  st.sampled_from(["", "blended", "stop_at_waypoints"]), st.just(""), names,
                  st.sampled_from(["kinematic", "physics"]), st.none() | st.integers(0, 50))
checks = st.builds(CheckRecord, st.sampled_from(["rest", "stack_intact", "in_slot"]), names, names, st.booleans(),
                   secs, st.lists(names, max_size=2).map(tuple))
actions = st.builds(ActionRecord, st.integers(0, 30), st.sampled_from(["stack", "place", "return"]),
                    st.integers(0, 5), st.lists(names, max_size=3).map(tuple), names, secs, secs, st.booleans(),
                    st.lists(steps, max_size=3).map(tuple), st.lists(checks, max_size=2).map(tuple), st.booleans())
failures = st.builds(Failure, st.integers(0, 30), names, names, names, names)
reports = st.builds(ExecutionReport, names, names, st.integers(0, 99), st.lists(st.lists(names, min_size=1).map(tuple),
                    max_size=3).map(tuple), st.lists(actions, max_size=4).map(tuple),
                    st.lists(checks, max_size=2).map(tuple), st.lists(failures, max_size=1).map(tuple),
                    st.dictionaries(names, secs, max_size=2))


@settings(max_examples=60, deadline=None)
@given(reports)
def test_report_round_trips_and_totals_add_up(report):
    d = report.to_dict()
    again = ExecutionReport.from_dict(json.loads(json.dumps(d)))
    assert again.to_dict() == d
    assert d["totals"]["planned_s"] == sum(a.planned_s for a in report.actions)
    assert d["totals"]["executed_s"] == sum(a.executed_s for a in report.actions)
    if report.failures or any(not a.success for a in report.actions):
        assert not d["success"]
    assert "wall" not in report.deterministic_dict()


def test_a_failure_or_a_failed_final_check_makes_the_run_unsuccessful():
    ok = ActionRecord(0, "stack", 0, ("a",), "b", 1.0, 2.0, True)
    assert ExecutionReport("s", "m", 0, (("b", "a"),), (ok,)).success
    bad_check = CheckRecord("in_slot", "a", "slot_b", False, 0.05, ("50 mm from the centre of slot_b",))
    assert not ExecutionReport("s", "m", 0, (("b", "a"),), (ok,), (bad_check,)).success
    failure = Failure(0, "stack", "a", "pick", "out of reach")
    report = ExecutionReport("s", "m", 0, (("b", "a"),), (ok,), (), (failure,))
    assert not report.success
    assert "action 0 (stack) on a failed at pick: out of reach" == failure.message()
    assert report.ratio == 2.0


def test_step_starts_place_overlapping_steps_and_count_them_once():
    """A step without an offset starts when everything before it has ended; one with an offset that
    long after the last step without one started; the span ends with whichever ends last."""
    from tamp.execution.report import step_starts

    steps = [StepRecord("transit", "tuck", 0.5), StepRecord("base", "drive", 3.0, offset_s=0.0),
             StepRecord("transit", "pre-grasp", 1.0, offset_s=2.0), StepRecord("approach", "approach", 0.4),
             StepRecord("base", "short drive", 0.5), StepRecord("transit", "long transit", 1.2, offset_s=0.0)]
    starts, span = step_starts(steps)
    assert starts == pytest.approx([0.0, 0.0, 2.0, 3.0, 3.4, 3.4])
    assert span == pytest.approx(4.6)  # the long transit outlasts its drive
    assert span < sum(s.duration_s for s in steps)
    assert step_starts([StepRecord("settle", "s", 0.4), StepRecord("gripper", "g", 0.2)])[1] == pytest.approx(0.6)
