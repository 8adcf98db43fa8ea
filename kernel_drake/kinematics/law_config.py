"""The kernel laws' parameters as a scenario states them (`kernel.law`, `kernel.force_aware`,
`kernel.planned`, the calibrated rate): data and their checks, importable without the laws
(`kernel_drake.kinematics.force_aware`, `planned_law`, `reach`, `capacity`) or pydrake."""

from dataclasses import dataclass

from kernel_drake.config import scenario_choice, scenario_error, scenario_number

# The one calibrated number of the paper's reproduction: the q7 rate that makes the single
# kernel trajectory's theoretical orientation error at 3 s equal the paper's 0.1846 rad.
# `kernel-drake calibrate` recomputes it.
CALIBRATED_Q7_RATE_RAD_PER_S = 0.25876
MARGIN = 1.1  # every posture on the path holds the current push × this
MIN_GAIN = 0.02  # the target improves q0's limit by more than this (relative), or the arm stands still
STEP_RAD = 0.05  # walk step of an independent joint along the manifold
MAX_STEPS = 60  # per walk and sense (3 rad at the default step)
KERNEL_LAWS = ("linear", "force_aware")
PATH_RULES = ("keep", "timed")  # kernel.planned.rule


@dataclass
class ForceAwareConfig:
    """Parameters of the force-aware kernel law (`kernel.law: force_aware`); see `kernel_drake.kinematics.force_aware`."""

    gain_rad2_per_s: float = 8.0  # k: rad/s of ω per unit of margin per rad along the kernel
    comfortable_margin: float = 0.3  # m_c: at and above it the law commands zero rate
    transition: float = 0.1  # w: the gate rises from 0 at m_c to 1 at m_c − w
    softmin_sharpness: float = 40.0  # β of the soft-min over the joints
    step_rad: float = 1e-3  # h: central-difference step along each kernel direction
    # a: each segment's ω within a·period of the previous one's (rad/s²; 0: no limit)
    max_rate_change_rad_per_s2: float = 0.5

    def validate(self) -> None:
        """Check every field of the `kernel.force_aware` section; raises ScenarioError naming the field."""
        for name in ("gain_rad2_per_s", "transition", "softmin_sharpness", "step_rad"):
            scenario_number(f"kernel.force_aware.{name}", getattr(self, name), positive=True)
        scenario_number("kernel.force_aware.max_rate_change_rad_per_s2", self.max_rate_change_rad_per_s2,
                        non_negative=True)  # fmt: skip
        scenario_number("kernel.force_aware.comfortable_margin", self.comfortable_margin)
        if not 0 < self.comfortable_margin <= 1:
            raise scenario_error("kernel.force_aware.comfortable_margin", "must be in (0, 1]")
        if self.step_rad > 0.1:
            raise scenario_error("kernel.force_aware.step_rad", "must be at most 0.1 rad")


@dataclass
class PlannedConfig:
    """Parameters of the planned kernel law (`kernel.law: planned`); see `kernel_drake.kinematics.planned_law`."""

    margin: float = MARGIN  # every posture on the path holds the push × this
    min_gain: float = MIN_GAIN  # the target beats the start by more than this, or stand still
    keep_ratio: float = 1.0  # every posture on the path holds at least this × the start's limit
    # which postures a path may pass: "keep" (at least keep_ratio × the start's limit) or "timed"
    # (those that still hold the push, growing at its sensed rate, when the arm gets there)
    rule: str = "keep"
    time_margin: float = 1.25  # timed: the predicted time to each posture × this
    settle_s: float = 0.3  # timed: the keep rule until the push has been sensed this long (its rise estimate settles)
    velocity_fraction: float = 1.0  # every joint's planned rate within this × its velocity limit
    replan_angle_rad: float = 0.1  # replan when the filtered push turns by more than this
    replan_force_ratio: float = 1.1  # … or grows beyond this × the planned magnitude
    filter_time_constant_s: float = 0.1  # of the push's low-pass
    min_force_N: float = 5.0  # below it no push is sensed: hold still
    max_rate_change_rad_per_s2: float = 0.5  # a: each segment's ω within a·period of the previous one's
    arrive_rad: float = 0.005  # within this of the target (independent joints, norm) the law holds still
    step_rad: float = STEP_RAD  # the manifold's sampling step (`capacity.self_motion_postures`)
    max_steps: int = MAX_STEPS  # per walk and sense

    def validate(self) -> None:
        """Check every field of the `kernel.planned` section; raises ScenarioError naming the field."""
        for name in ("replan_angle_rad", "filter_time_constant_s", "max_rate_change_rad_per_s2", "arrive_rad",
                     "step_rad"):  # fmt: skip
            scenario_number(f"kernel.planned.{name}", getattr(self, name), positive=True)
        for name in ("min_gain", "min_force_N", "keep_ratio", "settle_s"):
            scenario_number(f"kernel.planned.{name}", getattr(self, name), non_negative=True)
        scenario_choice("kernel.planned.rule", self.rule, PATH_RULES)
        if self.keep_ratio > 1.0:
            raise scenario_error("kernel.planned.keep_ratio", f"must be at most 1, got {self.keep_ratio:g}")
        for name in ("margin", "replan_force_ratio", "time_margin"):
            scenario_number(f"kernel.planned.{name}", getattr(self, name))
            if getattr(self, name) < 1.0:
                raise scenario_error(f"kernel.planned.{name}", "must be at least 1")
        scenario_number("kernel.planned.velocity_fraction", self.velocity_fraction, positive=True)
        if self.velocity_fraction > 1.0:
            raise scenario_error(
                "kernel.planned.velocity_fraction", f"must be at most 1, got {self.velocity_fraction:g}"
            )
        if self.step_rad > 0.2:
            raise scenario_error("kernel.planned.step_rad", "must be at most 0.2 rad")
        if not 1 <= self.max_steps <= 200:
            raise scenario_error("kernel.planned.max_steps", f"must be 1 to 200, got {self.max_steps}")
