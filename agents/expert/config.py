"""Settings and live counters of the ReloPush expert (``agents.expert``)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

from agents.expert.tracker import TrackerConfig
from planners.plan import PlanFailure
from relopush_gym.envs.state_source import GoalTolerance
from relopush_gym.validation import require_finite


@dataclass(frozen=True, slots=True)
class ExpertConfig:
    """Closed-loop settings of :class:`ReloPushExpert`.

    Attributes:
        tracker: Path tracker settings.
        planner_margin: Obstacle inflation [m] of the planner the expert builds by default.
            Plans with zero clearance brush boxes when executed; 3 cm removed every such
            incident on the paper instances (docs/expert.md).
        planner_wall_margin: Wall clearance [m] asked of the first plan; when that plan
            fails (a goal fitted just inside a wall cannot meet it), the expert re-plans
            without it, and at last without any margin (``planning.execution_planner``).
        time_budget_s: Planning budget per plan call [s].
        contact_gap: The box counts as off the bumper when it is this far ahead of contact [m].
        contact_lateral: ... or this far sideways from the bumper's centre [m].
        drift_tolerance: Re-plan when a pushed box is this far from its planned pose [m].
        bystander_tolerance: Re-plan when a box not being pushed moved this far [m].
        yaw_tolerance: ... or turned this far (modulo 90 degrees), and count a contact loss
            when a pushed box turns this far on the bumper relative to the plan [rad].
        retreat: How far to back off before a re-plan that interrupts a push [m].
        settle_step: Boxes count as at rest when none moved more than this in a step [m].
        settle_time_s: Longest wait for the boxes to come to rest before a re-plan [s].
        max_replans: Give up (stop the car) after this many re-plans in one episode.
        latency_steps: Control steps by which the car applies a command late (0: none).
            The tracker then steers and stops the pose predicted after the commands still
            in flight (a Smith predictor), not the measured one.
        closed_loop: Re-plan on the triggers above. False runs the first plan open loop, as
            the paper's robot did; contact losses are still counted (once per push).
        corrections: Answer a box resting near but outside its goal with corrective pushes
            (``planners.correction``): first for a "goal" re-plan, and after the full
            planner fails for any other (``agents.expert.repair``).
        correction_budget_s: Planning budget of one corrective re-plan [s].
        anticipate_slide: Stop each delivering push where the box will come to rest: short
            of the planned end by the slide estimated from the floor model and learnt from
            the episode's earlier pushes (``agents.expert.slide``). None: on for a car
            with a motor deadband (``tracker.min_speed > 0``, see :func:`for_actuation`),
            which cannot creep to its stop, so boxes slide on after it.
        slide_friction: Floor friction [-] of the slide's prior (the floor model's nominal).
        slide_window_s: A push's slide is measured this long after its stop [s].
        goal_margin: The expert's own at-goal test is this much [m] stricter than the env's
            tolerance (noisy poses: a box measured just inside may be just outside).
        goal_yaw_margin: ... and this much [rad] in yaw.
    """

    tracker: TrackerConfig = field(default_factory=TrackerConfig)
    planner_margin: float = 0.03
    planner_wall_margin: float = 0.02
    time_budget_s: float = 10.0
    contact_gap: float = 0.03
    contact_lateral: float = 0.06
    drift_tolerance: float = 0.08
    bystander_tolerance: float = 0.03
    yaw_tolerance: float = math.radians(6.0)
    retreat: float = 0.2
    settle_step: float = 5e-4
    settle_time_s: float = 2.0
    max_replans: int = 8
    latency_steps: int = 0
    closed_loop: bool = True
    corrections: bool = True
    correction_budget_s: float = 5.0
    anticipate_slide: bool | None = None
    slide_friction: float = 0.4
    slide_window_s: float = 1.0
    goal_margin: float = 0.0
    goal_yaw_margin: float = 0.0

    def __post_init__(self) -> None:
        require_finite(self, ("time_budget_s", "contact_gap", "contact_lateral",
                              "drift_tolerance", "bystander_tolerance", "yaw_tolerance",
                              "retreat", "settle_step", "settle_time_s",
                              "correction_budget_s", "slide_friction", "slide_window_s"))
        require_finite(self, ("goal_margin", "goal_yaw_margin"), strict=False)
        require_finite(self, ("planner_margin", "planner_wall_margin"), strict=False)
        if self.latency_steps < 0:
            raise ValueError(f"ExpertConfig.latency_steps must be >= 0, got {self.latency_steps}")
        if self.max_replans < 0:
            raise ValueError(f"ExpertConfig.max_replans must be >= 0, got {self.max_replans}")

    def goal_test(self, tolerance: GoalTolerance) -> GoalTolerance:
        """The expert's own at-goal test: ``tolerance`` less the goal margins (at least half)."""
        if not self.goal_margin and not self.goal_yaw_margin:
            return tolerance
        return GoalTolerance(max(tolerance.position - self.goal_margin, tolerance.position / 2),
                             max(tolerance.yaw - self.goal_yaw_margin, tolerance.yaw / 2))


@dataclass(slots=True)
class ExecutionStats:
    """Live counters of one episode (reset at every new episode).

    Attributes:
        n_replans: Plan calls after the first one.
        n_contact_losses: Times a box left the bumper during a push.
        planning_time_s: Sum of the planning times of every plan call [s].
        max_box_error_m: Largest distance of a pushed box from its planned pose [m].
        replan_reasons: Why each re-plan happened ("contact", "drift", "bystander", "goal").
        failure: The planner's failure that stopped the expert, if any.
    """

    n_replans: int = 0
    n_contact_losses: int = 0
    planning_time_s: float = 0.0
    max_box_error_m: float = 0.0
    replan_reasons: list[str] = field(default_factory=list)
    failure: PlanFailure | None = None


def expert_config(time_budget_s: float = 10.0, max_replans: int = 8,
                  planner_margin: float = 0.03, cruise_speed: float | None = None,
                  closed_loop: bool = True, *, corrections: bool = True,
                  anticipate_slide: bool | None = None) -> ExpertConfig:
    """An :class:`ExpertConfig` from the command-line knobs (one cruise speed if given)."""
    tracker = TrackerConfig()
    if cruise_speed is not None:
        tracker = replace(tracker, push_speed=cruise_speed, free_speed=cruise_speed,
                          reverse_speed=cruise_speed)
    return ExpertConfig(tracker=tracker, planner_margin=planner_margin,
                        time_budget_s=time_budget_s, max_replans=max_replans,
                        closed_loop=closed_loop, corrections=corrections,
                        anticipate_slide=anticipate_slide)


def for_actuation(config: ExpertConfig, latency_steps: int, min_speed: float) -> ExpertConfig:
    """``config`` told the car's actuation: command latency [steps] and motor deadband [m/s].

    On the real car both are measured at bring-up (docs/hardware.md); in simulation
    :func:`expert_for_env` reads them off the env's randomization. A deadband also turns on
    the slide anticipation unless ``config.anticipate_slide`` is False.
    """
    tracker = replace(config.tracker, min_speed=float(min_speed))
    return replace(config, tracker=tracker, latency_steps=int(latency_steps))


def expert_for_env(config: ExpertConfig, env: Any) -> ExpertConfig:
    """``config`` told a ReloPush env's actuation model (command latency, motor deadband).

    Under the ``real_robot`` randomization the car applies commands a step late and cannot
    hold speeds inside the VESC's deadband; the expert is told both, as it would be after
    measuring them on the real car (docs/hardware.md). When it plans on noisy poses, its own
    at-goal test is three noise deviations stricter than the env's (``goal_margin``), so a
    box measured just inside the tolerance is not left just outside. Other envs leave
    ``config`` as it is.
    """
    rand = env.unwrapped.config.randomization_settings
    band = rand.speed_deadband
    if rand.noisy_state_source and (rand.position_noise or rand.yaw_noise):
        config = replace(config, goal_margin=3.0 * rand.position_noise,
                         goal_yaw_margin=3.0 * rand.yaw_noise)
    if not rand.action_latency and band is None:
        return config
    return for_actuation(config, rand.action_latency, band[2] if band is not None else 0.0)

