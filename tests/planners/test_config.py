"""PlannerConfig validation and the switches that define paper mode."""

from __future__ import annotations

import math

import pytest

from planners import FailureReason, PlanFailure, PlannerConfig, ReloPushPlanner
from relopush_gym.tasks.instances import load_scenarios


@pytest.mark.parametrize("field, value", [("r_push", -1.0), ("sample_step", 0.0),
                                          ("standoff", -0.1), ("time_budget_s", math.nan),
                                          ("max_prereloc_tries", -1), ("relocation_cells", 0),
                                          ("relocation_shots", 0)])
def test_bad_values_name_the_field(field: str, value: float) -> None:
    with pytest.raises(ValueError, match=field):
        PlannerConfig(**{field: value})


def test_defaults_are_the_reference_radii_and_paper_mode_switches_improvements_off() -> None:
    cfg = PlannerConfig()
    assert cfg.r_push == pytest.approx(1.5496433, abs=1e-6)
    assert cfg.r_free == pytest.approx(1.0085051, abs=1e-6)
    assert cfg.use_retry_orders and cfg.use_extended_prereloc
    paper = cfg.with_(paper_mode=True)
    assert not paper.use_retry_orders and not paper.use_extended_prereloc
    assert paper.with_(paper_mode=False) == cfg


def test_non_positive_budget_is_an_invalid_scenario_failure() -> None:
    result = ReloPushPlanner().plan(load_scenarios("m3", (4.0, 5.2))[0], time_budget_s=0.0)
    assert isinstance(result, PlanFailure)
    assert result.reason is FailureReason.INVALID_SCENARIO


def test_negative_parking_settings_are_rejected() -> None:
    with pytest.raises(ValueError, match="max_parks"):
        PlannerConfig(max_parks=-1)
    with pytest.raises(ValueError, match="park_targets"):
        PlannerConfig(park_targets=-1)
