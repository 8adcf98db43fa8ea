"""The trajectory source a scenario asks for, added to a diagram builder (`kernel_drake.sim.builder`):
the paper's kernel source (`kernel_drake.systems.kernel_source`), the pseudo-inverse baseline
(`kernel_drake.systems.baselines`), the drill's feed (`kernel_drake.systems.feed_source`) or the force-aware
kernel law (`kernel_drake.systems.force_aware_source`, with the sensor's wrench as an input; with a
drilling section `kernel_drake.systems.feed_source.ForceAwareFeedSource`)."""

from __future__ import annotations

from pydrake.systems.framework import DiagramBuilder, OutputPort

from kernel_drake.kinematics.force_aware import ForceAwareKernelLaw
from kernel_drake.kinematics.kernel_law import LinearKernelLaw
from kernel_drake.kinematics.sensibility import SingularConfigurationError
from kernel_drake.robot.arm import Arm
from kernel_drake.sim.scenario import Scenario, ScenarioError
from kernel_drake.systems.baselines import PseudoInverseNullSpaceSource
from kernel_drake.systems.feed_source import make_feed_source
from kernel_drake.systems.force_aware_source import ForceAwareTrajectorySource
from kernel_drake.systems.kernel_source import AnchoredTrajectorySource, KernelTrajectorySource


def add_trajectory_source(
    *, builder: DiagramBuilder, scenario: Scenario, arm: Arm, q0, independent, X_ref, source: str
) -> AnchoredTrajectorySource:
    """The scenario's trajectory source, named "kernel_source": the kernel source of the paper (with
    the force-aware law, `kernel.law: force_aware`, whose `wrench_sensor` input `connect_force_aware`
    connects), the pseudo-inverse baseline, or with a drilling section the feed source of either."""
    k = scenario.kernel
    hold = dict(min_singular_value=k.min_singular_value, limit_margin_rad=k.limit_margin_rad)
    if k.law == "force_aware":
        if arm.sensor_joint is None:
            raise ScenarioError(f"{source}: kernel.law: force_aware reads the force sensor, and "
                                f"{arm.model_path.name} has no 'ft_sensor' weld (see arm.sensor_between)")  # fmt: skip
        law, kind = (
            ForceAwareKernelLaw(arm, independent, k.rate_rad_per_s, k.force_aware, **hold),
            ForceAwareTrajectorySource,
        )
    else:
        law, kind = LinearKernelLaw(arm, independent, k.rate_rad_per_s, **hold), KernelTrajectorySource
    try:
        if scenario.drilling.enabled:  # the drill's feed along the tool axis (kernel_drake.systems.feed_source)
            system = make_feed_source(scenario, law, q0=q0, X_ref=X_ref)
        elif k.method == "pseudoinverse":
            system = PseudoInverseNullSpaceSource(
                law,
                q0=q0,
                X_ref=X_ref,
                period_s=scenario.servo.period_s,
                task_gain_per_s=k.task_gain_per_s,
                feedback=k.feedback,
            )
        else:
            system = kind(
                law, q0=q0, X_ref=X_ref, period_s=k.period_s, anchor=k.anchor,
                manifold_iterations=k.manifold_iterations, integration=k.integration,
                pose_feedback_gain_per_s=k.pose_feedback_gain_per_s,
            )  # fmt: skip
    except SingularConfigurationError as error:
        raise ScenarioError(f"{source}: arm.q0_rad: {error}") from None
    return builder.AddNamedSystem("kernel_source", system)


def connect_force_aware(*, builder: DiagramBuilder, source_system, wrench: OutputPort) -> None:
    """The sensor's wrench to the force-aware source (no such input for the linear law)."""
    if source_system.HasInputPort("wrench_sensor"):  # ForceAwareTrajectorySource, ForceAwareFeedSource
        builder.Connect(wrench, source_system.GetInputPort("wrench_sensor"))
