"""The `kernel` section of a scenario: the kernel law, its independent joints and rates, the
re-anchoring, the method, checked without building the trajectory source
(`kernel_drake.systems.kernel_source`)."""

from dataclasses import dataclass, field

from kernel_drake.config import scenario_choice, scenario_error, scenario_number, scenario_numbers
from kernel_drake.kinematics.law_config import (
    CALIBRATED_Q7_RATE_RAD_PER_S,
    KERNEL_LAWS,
    ForceAwareConfig,
    PlannedConfig,
)

ANCHOR_SOURCES = ("planned", "measured", "projected")
LAWS = (*KERNEL_LAWS, "planned")  # kernel.law


@dataclass
class KernelConfig:
    """The kernel trajectory (paper section 3): a linear law on the independent joints."""

    independent_joints: list[str] = field(default_factory=lambda: ["joint7"])
    rate_rad_per_s: list[float] = field(default_factory=lambda: [CALIBRATED_Q7_RATE_RAD_PER_S])
    period_s: float = 0.0  # re-anchoring ("updating A and L"); 0 = one kernel trajectory
    # planned: the new anchor is q_d (trajectories generated in advance); measured: the measured
    # configuration; projected: q_d plus the part of the measured deflection that lies in SF_0.
    anchor: str = "planned"
    min_singular_value: float = 0.01  # hold the self-motion below this σ_min of the Jacobian
    limit_margin_rad: float = 0.05  # stop the self-motion this far short of a joint limit
    manifold_iterations: int = 0  # Gauss-Newton steps pulling each anchor onto the reference pose
    integration: str = "euler"  # each segment's direction at its anchor (euler) or its midpoint
    pose_feedback_gain_per_s: float = 0.0  # online anchors: integral feedback of the measured pose
    # kernel: the paper's kernel trajectories; pseudoinverse: the conventional method (J⁺ task
    # feedback plus null-space self-motion, every servo sample; see kernel_drake.systems.baselines).
    method: str = "kernel"
    task_gain_per_s: float = 20.0  # pseudoinverse only: K_task
    feedback: str = "desired"  # pseudoinverse only: pose error of the desired or the measured joints
    # linear: the paper's constant rates; force_aware: rates up the torque margin's gradient under
    # the measured wrench, capped at |rate_rad_per_s| (kernel_drake.kinematics.force_aware).
    # planned: along the widest path to the best reachable posture for the sensed push
    # (kernel_drake.kinematics.planned_law).
    law: str = "linear"
    force_aware: ForceAwareConfig = field(default_factory=ForceAwareConfig)
    planned: PlannedConfig = field(default_factory=PlannedConfig)

    def validate(self) -> None:
        """Check every field of the `kernel` section, its law too; raises ScenarioError naming the field."""
        scenario_choice("kernel.anchor", self.anchor, ANCHOR_SOURCES)
        if not self.independent_joints:
            raise scenario_error("kernel.independent_joints", "name at least one joint")
        if len(set(self.independent_joints)) != len(self.independent_joints):
            raise scenario_error("kernel.independent_joints", "a joint is named twice")
        scenario_numbers("kernel.rate_rad_per_s", self.rate_rad_per_s, length=len(self.independent_joints))
        for name in (
            "period_s",
            "min_singular_value",
            "limit_margin_rad",
            "task_gain_per_s",
            "pose_feedback_gain_per_s",
        ):
            scenario_number(f"kernel.{name}", getattr(self, name), non_negative=True)
        scenario_choice("kernel.method", self.method, ("kernel", "pseudoinverse"))
        scenario_choice("kernel.feedback", self.feedback, ("desired", "measured"))
        scenario_choice("kernel.integration", self.integration, ("euler", "midpoint"))
        if self.pose_feedback_gain_per_s and (self.anchor == "planned" or self.period_s == 0):
            raise scenario_error(
                "kernel.pose_feedback_gain_per_s", "needs online anchors (measured or projected, period_s > 0)"
            )
        if self.pose_feedback_gain_per_s * self.period_s >= 1.0:
            raise scenario_error(
                "kernel.pose_feedback_gain_per_s", "gain × period must be below 1 for a stable correction"
            )
        if self.integration == "midpoint" and self.period_s == 0:
            raise scenario_error("kernel.integration", "midpoint needs re-anchoring (kernel.period_s > 0)")
        if not 0 <= self.manifold_iterations <= 10:
            raise scenario_error("kernel.manifold_iterations", f"must be 0 to 10, got {self.manifold_iterations}")
        self._validate_law()

    def _validate_law(self) -> None:
        scenario_choice("kernel.law", self.law, LAWS)
        self.force_aware.validate()
        self.planned.validate()
        if self.law == "linear":
            return
        name = {"force_aware": "the force-aware law", "planned": "the planned law"}[self.law]
        if self.method == "pseudoinverse":
            raise scenario_error("kernel.law", f"{self.law} is a kernel law: not with method pseudoinverse")
        if self.period_s == 0:
            raise scenario_error("kernel.period_s", f"{name} re-anchors: needs period_s > 0")
        if self.integration != "euler":
            raise scenario_error("kernel.integration", f"{name} integrates at its anchor (euler)")
        if not any(self.rate_rad_per_s):
            raise scenario_error("kernel.rate_rad_per_s", f"{name}'s rate caps are all zero")

    def independent_indices(self, arm) -> list[int]:
        """Position indices of the independent joints in `arm`, n − 6 of them."""
        for name in self.independent_joints:
            if name not in arm.joint_names:
                raise scenario_error(
                    "kernel.independent_joints",
                    f"no joint {name!r} in {arm.model_path.name} (joints: {', '.join(arm.joint_names)})",
                )
        if len(self.independent_joints) != arm.n - 6:
            raise scenario_error(
                "kernel.independent_joints",
                f"a {arm.n}-joint arm has {arm.n - 6} independent "
                f"kernel parameter(s), {len(self.independent_joints)} named",
            )
        return [arm.joint_names.index(name) for name in self.independent_joints]
