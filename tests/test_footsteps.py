"""Footstep generators, validation and plan files."""

import itertools
import json
import math

import numpy as np
import pytest

from zmpwalk.exceptions import InvalidFootstepPlan, InvalidParameter, PlanFileError
from zmpwalk.footsteps import (
    Footstep,
    FootstepPlan,
    SoleShape,
    StepLimits,
    StepTiming,
    arc,
    load_plan,
    plan_to_dict,
    sideways,
    straight,
    turn_in_place,
)


def _alternates(plan: FootstepPlan) -> bool:
    sides = [s.side for s in plan.footsteps]
    return all(a != b for a, b in itertools.pairwise(sides)) and sides[0] != sides[1]


def test_straight_forward_and_backward() -> None:
    for length in (0.2, -0.15):
        plan = straight(10, length, 0.2).validate()
        assert plan.n_steps == 11  # 10 steps and the closing step
        assert _alternates(plan)
        last_two = plan.footsteps[-2:]
        assert {s.side for s in last_two} == {"left", "right"}
        for s in last_two:
            assert s.x == pytest.approx(10 * length)
        xs = [s.x for s in plan.footsteps[2:-1]]
        assert np.allclose(np.diff(xs), length)
        for s in plan.footsteps:
            assert abs(s.y) == pytest.approx(0.1)


def test_sideways_moves_the_body() -> None:
    plan = sideways(4, 0.1, 0.2).validate()
    mid = 0.5 * (plan.footsteps[-1].y + plan.footsteps[-2].y)
    assert mid == pytest.approx(0.4)
    assert all(s.x == 0.0 for s in plan.footsteps)
    right = sideways(3, -0.1, 0.2).validate()
    assert 0.5 * (right.footsteps[-1].y + right.footsteps[-2].y) == pytest.approx(-0.3)


def test_arc_turns_and_keeps_width() -> None:
    turn = math.radians(10)
    plan = arc(6, 0.15, 0.2, turn).validate()
    assert plan.footsteps[-1].yaw == pytest.approx(6 * turn)
    assert plan.footsteps[-2].yaw == pytest.approx(6 * turn)
    # final feet are width apart, perpendicular to the final heading
    a, b = plan.footsteps[-2:]
    d = np.array([a.x - b.x, a.y - b.y])
    assert np.linalg.norm(d) == pytest.approx(0.2)
    assert abs(d @ np.array([math.cos(6 * turn), math.sin(6 * turn)])) < 1e-12
    # midpoint of the feet lies on the arc of radius step_length / turn
    radius = 0.15 / turn
    mid = 0.5 * (a.position_in_world + b.position_in_world)
    assert np.linalg.norm(mid - np.array([0.0, radius])) == pytest.approx(radius)


def test_turn_in_place_keeps_midpoint() -> None:
    plan = turn_in_place(4, 0.22, math.radians(-15)).validate()
    a, b = plan.footsteps[-2:]
    np.testing.assert_allclose(0.5 * (a.position_in_world + b.position_in_world), 0.0, atol=1e-12)
    assert a.yaw == pytest.approx(math.radians(-60))


@pytest.mark.parametrize(
    ("make", "match"),
    [
        (lambda: straight(3, 0.5, 0.2), "max_step_length"),
        (lambda: straight(3, 0.2, 0.05), "min_step_width|overlap"),
        (lambda: straight(3, 0.2, 0.6), "max_step_width"),
        (lambda: arc(3, 0.1, 0.2, math.radians(40)), "max_yaw_change"),
        (
            lambda: FootstepPlan(straight(2, 0.2, 0.2).footsteps, StepTiming(single_support=0)),
            "single_support",
        ),
        (
            lambda: FootstepPlan(straight(2, 0.2, 0.2).footsteps, StepTiming(double_support=-1)),
            "double_support",
        ),
        (
            lambda: FootstepPlan(
                straight(2, 0.2, 0.2).footsteps, StepTiming(initial_standing=math.nan)
            ),
            "initial_standing",
        ),
        (
            lambda: FootstepPlan(
                (Footstep(0, 0.1, 0, "left"), Footstep(math.inf, -0.1, 0, "right"))
            ),
            r"footsteps\[1\]\.x",
        ),
        (
            lambda: FootstepPlan((Footstep(0, 0.1, 0, "left"), Footstep(0, -0.1, 0, "left"))),
            "one left and one right",
        ),
        (
            lambda: FootstepPlan(
                (
                    Footstep(0, 0.1, 0, "left"),
                    Footstep(0, -0.1, 0, "right"),
                    Footstep(0.1, -0.1, 0, "right"),
                )
            ),
            "alternate",
        ),
    ],
)
def test_validation_names_field_and_bound(make, match) -> None:
    with pytest.raises(InvalidFootstepPlan, match=match):
        make().validate()


def test_a_step_at_the_length_limit_is_allowed() -> None:
    limit = StepLimits().max_step_length
    straight(3, limit, 0.2).validate()
    with pytest.raises(InvalidFootstepPlan, match="max_step_length"):
        straight(3, limit + 1e-6, 0.2).validate()


def test_overlap_detected_with_yaw_even_when_width_is_fine() -> None:
    """Two soles 0.13 m apart laterally but one rotated by 30 deg overlap at the toes."""
    steps = (
        Footstep(0.0, 0.065, 0.0, "left"),
        Footstep(0.0, -0.065, math.radians(30), "right"),
    )
    with pytest.raises(InvalidFootstepPlan, match="overlap"):
        FootstepPlan(steps).validate()


@pytest.mark.parametrize("y0", [0.0, 0.5309770984650385, 12.345])
def test_soles_side_by_side_at_the_least_width_touch_without_overlapping(y0) -> None:
    """Soles one sole width (0.12 m) apart, the width taken in floating point from any
    y, touch along their edges; 1 mm closer, they overlap."""
    width = SoleShape().width
    for gap, ok in ((0.0, True), (-1e-3, False)):
        right_y = y0 - 0.4 * width  # side-step prints as a walker writes them
        left_y = right_y + width + gap
        steps = (Footstep(0.0, left_y, 0.0, "left"), Footstep(0.0, right_y, 0.0, "right"))
        plan = FootstepPlan((*steps, Footstep(0.0, left_y + 0.1, 0.0, "left")))
        limits = StepLimits(min_step_width=min(width, width + gap))
        if ok:
            plan.validate(limits)
        else:
            with pytest.raises(InvalidFootstepPlan, match="overlap"):
                plan.validate(limits)


def test_limits_can_be_set() -> None:
    plan = straight(3, 0.5, 0.2)
    plan.validate(StepLimits(max_step_length=0.6))


def test_generator_arguments_checked() -> None:
    with pytest.raises(InvalidParameter, match="steps"):
        straight(0, 0.2, 0.2)
    with pytest.raises(InvalidParameter, match="step_width"):
        straight(3, 0.2, 0.0)
    with pytest.raises(InvalidParameter, match="step_length"):
        straight(3, math.nan, 0.2)
    with pytest.raises(InvalidParameter, match="turn"):
        turn_in_place(3, 0.2, 0.0)


def test_plan_file_round_trip_yaml_and_json(tmp_path) -> None:
    plan = arc(4, 0.15, 0.2, 0.1, StepTiming(0.6, 0.15, 0.5, 0.7))
    data = plan_to_dict(plan)
    p = tmp_path / "plan.json"
    p.write_text(json.dumps(data))
    assert load_plan(p) == plan
    import yaml

    y = tmp_path / "plan.yaml"
    y.write_text(yaml.safe_dump(data))
    assert load_plan(y) == plan


def test_example_plan_file_is_valid() -> None:
    from pathlib import Path

    plan = load_plan(Path(__file__).parents[1] / "examples" / "footsteps.yaml").validate()
    assert plan.footsteps[3].yaw == pytest.approx(math.radians(-10))


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("footsteps: [", "not valid YAML"),
        ("- 1\n- 2", "top level"),
        ("footsteps: {a: 1}", "must be a list"),
        ("footsteps:\n  - {side: left, x: 0}", "missing 'y'"),
        ("footsteps:\n  - {side: up, x: 0, y: 0}", "side"),
        ("footsteps:\n  - {side: left, x: zero, y: 0}", r"footsteps\[0\]\.x must be a number"),
        ("footsteps:\n  - {side: left, x: 0, y: 0, z: 1}", "unknown keys"),
        ("timing: {single: 1}\nfootsteps: []", "unknown timing keys"),
        ("steps: []", "unknown keys"),
    ],
)
def test_malformed_plan_files(tmp_path, text, match) -> None:
    p = tmp_path / "bad.yaml"
    p.write_text(text)
    with pytest.raises(PlanFileError, match=match):
        load_plan(p)


def test_missing_plan_file(tmp_path) -> None:
    with pytest.raises(PlanFileError, match="does not exist"):
        load_plan(tmp_path / "nope.yaml")
