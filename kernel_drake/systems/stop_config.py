"""The `stop` section of a scenario: when a run stops early (blow-up, joint ranges, pose
tolerances, wall time), checked without building the watchdog (`kernel_drake.systems.watchdog`)."""

import dataclasses
from dataclasses import dataclass

from kernel_drake.config import scenario_choice, scenario_error, scenario_number

BLOW_UP_LIMIT = 1e3  # a state entry (rad, rad/s) beyond this, or a non-finite one: the simulation blew up
MAX_WALL_TIME_S = 3600.0  # no run may ask for more
# The "held" criterion's thresholds (the force envelope's, `kernel_drake.experiments.envelope`, and the
# force-aware comparison's, `kernel_drake.experiments.force_aware_compare`): deviation from the theoretical pose,
# the longest torque saturation.
HELD_DEVIATION_RAD = 0.005
HELD_DEVIATION_M = 0.002
HELD_SATURATION_S = 0.01
# Named stop criteria: the fields each fills in where the scenario leaves them at their defaults.
CRITERIA = {
    "": {},
    "held": {"max_deviation_rad": HELD_DEVIATION_RAD, "max_deviation_m": HELD_DEVIATION_M,
             "max_saturation_s": HELD_SATURATION_S, "source_holds": True},
}  # fmt: skip


@dataclass
class StopConfig:
    """When a run stops before its duration (the scenario's `stop` section)."""

    joint_ranges: bool = True  # stop when a joint leaves its position range ...
    joint_range_margin_rad: float = 0.0  # ... by more than this
    velocity_limits: bool = True  # stop when a joint rate exceeds its velocity limit ...
    velocity_limit_factor: float = 1.0  # ... times this
    max_orientation_error_rad: float = 0.0  # measured tool orientation error against the start; 0 = none
    max_position_error_m: float = 0.0  # measured tool position error (norm) against the start; 0 = none
    max_deviation_rad: float = 0.0  # angle between the measured and the theoretical tool orientation; 0 = none
    max_deviation_m: float = 0.0  # distance between the measured and the theoretical tool point; 0 = none
    max_wall_time_s: float = 600.0  # the run's wall-time budget
    max_saturation_s: float = 0.0  # a joint's torque saturated for longer than this (s); 0 = none
    source_holds: bool = False  # stop when the trajectory source holds or stops short of a joint limit
    criterion: str = ""  # a named criterion (CRITERIA: "held"); "" = only the fields above

    def validate(self) -> None:
        """Check every field of the `stop` section; raises ScenarioError naming the field."""
        scenario_choice("stop.criterion", self.criterion, tuple(CRITERIA))
        for name in ("joint_range_margin_rad", "max_orientation_error_rad", "max_position_error_m",
                     "max_deviation_rad", "max_deviation_m", "max_saturation_s"):  # fmt: skip
            scenario_number(f"stop.{name}", getattr(self, name), non_negative=True)
        scenario_number("stop.velocity_limit_factor", self.velocity_limit_factor, positive=True)
        scenario_number("stop.max_wall_time_s", self.max_wall_time_s, positive=True)
        if self.max_wall_time_s > MAX_WALL_TIME_S:
            raise scenario_error("stop.max_wall_time_s", f"{self.max_wall_time_s:g} s is beyond {MAX_WALL_TIME_S:g} s")

    def resolved(self) -> "StopConfig":
        """The criteria the run checks: the named criterion's fields where this one has its defaults."""
        default = StopConfig()
        filled = {k: v for k, v in CRITERIA[self.criterion].items() if getattr(self, k) == getattr(default, k)}
        return dataclasses.replace(self, **filled)
