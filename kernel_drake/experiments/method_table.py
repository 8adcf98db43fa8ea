"""The methods `kernel-drake compare` compares and the pushes it applies, as scenario YAML: what the
command offers before anything is simulated (`kernel_drake.experiments.methods` runs them)."""

from __future__ import annotations

from typing import NamedTuple

__all__ = ["METHODS", "PUSHES", "PUSH_YAML", "Method"]

PUSHES = ("none", "frontal", "below", "left")
PUSH_YAML = "pushes: [{direction: %s, peak_N: 10.0, start_s: 0.5, rise_s: 0.3, hold_s: 1.5, fall_s: 0.3}]"


class Method(NamedTuple):
    """A compared method: its description and its scenario YAML (without the push)."""

    description: str
    yaml: str  # the scenario YAML, without the push


METHODS = {
    "paper_planned_1s": Method(
        "the paper's method as it ran it: planned anchors every 1 s", "kernel: {period_s: 1.0, anchor: planned}"
    ),
    "paper_planned_none": Method(
        "one kernel trajectory, never re-anchored (the paper's push-from-below run)",
        "kernel: {period_s: 0.0, anchor: planned}",
    ),
    "online_measured_3ms": Method(
        "the paper's proposal taken literally: measured anchors every 3 servo samples",
        "kernel: {period_s: 0.003, anchor: measured}",
    ),
    "online_projected_3ms": Method(
        "projected anchors every 3 samples, midpoint segments",
        "kernel: {period_s: 0.003, anchor: projected, integration: midpoint}",
    ),
    "online_projected_3ms_manifold": Method(
        "projected anchors + manifold correction (drift-free)",
        "kernel: {period_s: 0.003, anchor: projected, integration: midpoint, manifold_iterations: 1}",
    ),
    "online_projected_3ms_pose_feedback": Method(
        "projected anchors + measured-pose feedback 20/s (ours, best under pushes)",
        "kernel: {period_s: 0.003, anchor: projected, integration: midpoint, pose_feedback_gain_per_s: 20.0}",
    ),
    "pseudoinverse_desired": Method(
        "(a) J⁺ task feedback (20/s) on the desired pose + null-space self-motion",
        "kernel: {method: pseudoinverse, task_gain_per_s: 20.0, feedback: desired}",
    ),
    "pseudoinverse_measured": Method(
        "(a) the same closed on the measured pose (closed-loop differential IK)",
        "kernel: {method: pseudoinverse, task_gain_per_s: 20.0, feedback: measured}",
    ),
    "hold_still": Method("(b) holding the start configuration: no self-motion", "kernel: {rate_rad_per_s: [0.0]}"),
    "null_space_compliant": Method(
        "(c) projected anchors with a servo 10x softer along SF_0",
        "kernel: {period_s: 0.003, anchor: projected, integration: midpoint}\nservo: {null_space_stiffness_ratio: 0.1}",
    ),
}
