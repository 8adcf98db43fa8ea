"""The `servo` section of a scenario: the servo with standard corrections (eqs. 6-8) as data and
its checks, without building it (`kernel_drake.systems.servo`)."""

from dataclasses import dataclass

from kernel_drake.config import scenario_choice, scenario_error, scenario_number

FEEDFORWARD_FRAMES = ("sensor_frame", "last_link", "none")


@dataclass
class ServoConfig:
    """Servo control with standard corrections, eqs. (6)-(8); see `kernel_drake.systems.servo`."""

    period_s: float = 0.001  # sample period of the servo; 0 = continuous-time servo
    bandwidth_rad_per_s: float = 40.0  # K1 = ω², K2 = 2ζω (1/s², 1/s)
    damping_ratio: float = 1.0
    correction_gain: float = -1.0  # K of eq. (7), dimensionless; 0 switches the corrections off
    m1_per_s2: float = 1600.0  # M1 of V = M1 Δq + M2 Δq̇ + M3 Δq̈
    m2_per_s: float = 80.0
    m3: float = 0.0
    gravity_compensation: bool = True
    # N(q, F_ext) of eq. (8) from the sensor, through the Jacobian of: sensor_frame (the paper;
    # joint 7, beyond the sensor, gets none), last_link (joint 7 too), or none.
    force_feedforward: str = "sensor_frame"
    # Stiffness (and damping, by its square root) along SF_0 relative to across it: 1 = uniform,
    # below 1 the servo yields along the kernel, where a deflection does not move the tool.
    null_space_stiffness_ratio: float = 1.0
    # Add the servo model's viscous joint damping at the desired rates, B·q̇_d (N·m): a model whose
    # joints are damped (a URDF's <dynamics damping>) otherwise lags every moving joint by
    # B·q̇_d / stiffness. Off: the paper's eq. (8), which has no such term.
    damping_feedforward: bool = False
    # Add the servo model's joint friction at the desired rates (`hardware.friction`'s law and values,
    # the friction the servo's model knows): the self-motion otherwise drags each joint through its
    # Coulomb friction, with a lag F_c / stiffness. Off: the paper's eq. (8); nothing without friction.
    friction_feedforward: bool = False

    def validate(self) -> None:
        """Check every field of the `servo` section, and that the corrections are stable; raises ScenarioError naming
        the field."""
        scenario_choice("servo.force_feedforward", self.force_feedforward, FEEDFORWARD_FRAMES)
        scenario_number("servo.period_s", self.period_s, non_negative=True)
        scenario_number("servo.bandwidth_rad_per_s", self.bandwidth_rad_per_s, positive=True)
        scenario_number("servo.damping_ratio", self.damping_ratio, positive=True)
        for name in ("correction_gain", "m1_per_s2", "m2_per_s", "m3"):
            scenario_number(f"servo.{name}", getattr(self, name))
        scenario_number("servo.null_space_stiffness_ratio", self.null_space_stiffness_ratio, positive=True)
        if self.null_space_stiffness_ratio > 1:
            raise scenario_error("servo.null_space_stiffness_ratio", "must be in (0, 1]")
        K1, K2 = self.bandwidth_rad_per_s**2, 2.0 * self.damping_ratio * self.bandwidth_rad_per_s
        K = self.correction_gain
        # The correction dynamics (eq. 7 with V fed back) is s²(1 − K M3) + s(K2 − K M2) + (K1 − K M1).
        for coef, what in (
            (1 - K * self.m3, "1 - K*M3"),
            (K2 - K * self.m2_per_s, "K2 - K*M2"),
            (K1 - K * self.m1_per_s2, "K1 - K*M1"),
        ):
            if coef <= 0:
                raise scenario_error(
                    "servo.correction_gain",
                    f"unstable corrections: {what} = {coef:.4g} must be positive (K = {K}, eq. 7)",
                )
        if self.period_s > 0 and self.bandwidth_rad_per_s * self.period_s > 0.5:
            raise scenario_error(
                "servo.bandwidth_rad_per_s",
                f"bandwidth × period = "
                f"{self.bandwidth_rad_per_s * self.period_s:.3g} > 0.5: too fast for the sample rate",
            )
        if self.period_s == 0 and self.m3 != 0:
            raise scenario_error("servo.m3", "a continuous-time servo (period_s = 0) has no sampled Δq̈; set m3 to 0")
