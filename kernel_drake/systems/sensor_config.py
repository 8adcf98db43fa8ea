"""The `sensor` section of a scenario: the force/torque sensor's sampling and filtering, checked
without building the sensor (`kernel_drake.systems.force_sensor`)."""

from dataclasses import dataclass, field

from kernel_drake.config import scenario_choice, scenario_error, scenario_number, scenario_numbers


@dataclass
class SensorConfig:
    """The 6-axis force/torque sensor between the 6th and the 7th body."""

    period_s: float = 0.001  # sample period
    cutoff_hz: float = 200.0  # first-order low-pass; 0 = none
    tare: bool = True  # remove the weight of the bodies beyond the sensor
    # Six values each, torque (N·m) then force (N), in the sensor frame; [] = none.
    bias: list[float] = field(default_factory=list)
    noise_std: list[float] = field(default_factory=list)
    range: list[float] = field(default_factory=list)
    fault: str = ""  # "" (none), "stuck" (the reading freezes) or "dropout" (it reads zero)
    fault_window_s: list[float] = field(default_factory=list)  # [start, end) s of the fault

    def validate(self) -> None:
        """Check every field of the `sensor` section; raises ScenarioError naming the field."""
        scenario_number("sensor.period_s", self.period_s, positive=True)
        scenario_number("sensor.cutoff_hz", self.cutoff_hz, non_negative=True)
        for name in ("bias", "noise_std", "range"):
            scenario_numbers(f"sensor.{name}", getattr(self, name), length=6, allow_empty=True)
        if any(x < 0 for x in self.noise_std):
            raise scenario_error("sensor.noise_std", "must not be negative")
        if any(x <= 0 for x in self.range):
            raise scenario_error("sensor.range", "must be positive")
        scenario_choice("sensor.fault", self.fault, ("", "stuck", "dropout"))
        if self.fault:
            scenario_numbers("sensor.fault_window_s", self.fault_window_s, length=2)
            if not 0 <= self.fault_window_s[0] < self.fault_window_s[1]:
                raise scenario_error("sensor.fault_window_s", "needs 0 <= start < end")
        elif self.fault_window_s:
            raise scenario_error("sensor.fault_window_s", "only with a sensor.fault")
