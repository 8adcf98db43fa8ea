"""The `arm` section of a scenario: which model, which frames, where it starts. Its fields are
checked without the model (`validate`); what needs the model (`start`, `start_q`) loads the
kinematics when first called."""

from dataclasses import dataclass, field

import numpy as np

from kernel_drake.config import scenario_choice, scenario_error, scenario_numbers
from kernel_drake.imports import lazy

model_packages = lazy("kernel_drake.robot.model_packages")
reach = lazy("kernel_drake.kinematics.reach")
sensibility = lazy("kernel_drake.kinematics.sensibility")


# Start configuration of the paper's experiments on the default arm (rad). The paper gives none;
# `kernel-drake choose-start` reproduces the choice (tool in front at working height, the kernel
# pairing the paper reports, the best-conditioned such posture). See models/README.md.
PAPER_START_Q_RAD = (0.0, 0.35, 0.7, 0.4, -1.2, 0.65, 0.3)
START_CHOICES = ("q0", "best_for_force")  # arm.start_at


@dataclass
class ArmConfig:
    """The arm and where it starts."""

    # URDF/SDFormat path, relative to the scenario file, or package://NAME/PATH; "" = the paper's arm
    model: str = ""
    tool_frame: str = "tool"
    base_frame: str = ""  # "" = the model's root body
    q0_rad: list[float] = field(default_factory=lambda: list(PAPER_START_Q_RAD))
    sensor_between: list[str] = field(default_factory=list)  # [PARENT, CHILD] links: an ft_sensor weld; [] = none
    # start_at q0: at q0_rad; best_for_force: at the posture of q0_rad's self-motion (the same tool pose)
    # that holds the force start_force_N (N, W; on the point start_point_m of the last link) best
    # (kernel_drake.kinematics.reach)
    start_at: str = "q0"
    start_force_N: list[float] = field(default_factory=list)
    start_point_m: list[float] = field(default_factory=lambda: [0.1, 0.0, 0.0])

    def validate(self) -> None:
        """Check every field of the `arm` section; raises ScenarioError naming the field."""
        scenario_numbers("arm.q0_rad", self.q0_rad)
        scenario_choice("arm.start_at", self.start_at, START_CHOICES)
        scenario_numbers("arm.start_point_m", self.start_point_m, length=3)
        if self.start_at == "best_for_force":
            scenario_numbers("arm.start_force_N", self.start_force_N, length=3)
            if not np.linalg.norm(self.start_force_N) > 0:
                raise scenario_error("arm.start_force_N", "best_for_force needs a nonzero force")
        elif self.start_force_N:
            raise scenario_error("arm.start_force_N", "only with arm.start_at: best_for_force")
        if not self.tool_frame:
            raise scenario_error("arm.tool_frame", "must not be empty")
        links = self.sensor_between
        if links and (len(links) != 2 or not all(links) or links[0] == links[1]):
            raise scenario_error("arm.sensor_between", f"expected [] or two different link names, got {links}")

    def model_arguments(self) -> dict:
        """The keyword arguments of `add_arm` / `load_arm` for this model."""
        model = (model_packages.package_uri(self.model) or self.model) if self.model else None
        base = self.base_frame or None
        return {"model_path": model, "tool_frame": self.tool_frame, "base_frame": base,
                "sensor_between": list(self.sensor_between)}  # fmt: skip

    def start_q(self, arm, independent=None) -> np.ndarray:
        """The start configuration (rad): q0_rad checked against the model (`start`), then with
        `start_at: best_for_force` the best posture for `start_force_N` on its self-motion
        (`independent`: the kernel's independent joints, position indices)."""
        q0 = self.start(arm)
        if self.start_at == "q0":
            return q0
        if independent is None:
            raise scenario_error("arm.start_at", "best_for_force needs the kernel's independent joints")
        best = reach.best_posture(arm, q0, independent, self.start_force_N, self.start_point_m, margin=0.0)
        return best.posture_rad

    def start(self, arm) -> np.ndarray:
        """q0 checked against the model: its size, the joint limits, a non-singular start."""
        q0 = np.asarray(self.q0_rad, float)
        if q0.size != arm.n:
            raise scenario_error(
                "arm.q0_rad", f"expected {arm.n} joint angles for {arm.model_path.name}, got {q0.size}"
            )
        lo, hi = arm.q_lower_rad, arm.q_upper_rad
        outside = np.flatnonzero((q0 < lo) | (q0 > hi))
        if outside.size:
            j = outside[0]
            raise scenario_error(
                f"arm.q0_rad[{j}]",
                f"{q0[j]:.4g} rad is outside the limits [{lo[j]:.4g}, {hi[j]:.4g}] of {arm.joint_names[j]}",
            )
        s = sensibility.sensibility(arm, q0)
        if s.is_singular:
            raise scenario_error(
                "arm.q0_rad",
                f"singular start configuration (kernel dimension {s.dim_sf0}, "
                f"smallest singular value of the Jacobian {s.sigma_min:.2e})",
            )
        return q0
