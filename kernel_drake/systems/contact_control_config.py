"""The `task.control` settings of a conventional Cartesian force law (`task.method: impedance` or
`parallel`), checked without building the controller (`kernel_drake.systems.contact_control`)."""

from dataclasses import dataclass

from kernel_drake.config import scenario_number

METHODS = ("kernel", "impedance", "parallel")


@dataclass
class CartesianControlConfig:
    """The gains of the Cartesian torque law (module docstring)."""

    stiffness_N_per_m: float = 2000.0  # K_t
    rotational_stiffness_Nm_per_rad: float = 200.0  # K_r
    damping_ratio: float = 1.0  # ζ, of the Cartesian spring and of the null-space posture
    null_space_stiffness_Nm_per_rad: float = 20.0  # K_n
    force_proportional_gain: float = 0.0  # K_pf (dimensionless)
    force_integral_gain_per_s: float = 20.0  # K_if (1/s)

    def validate(self, where: str) -> None:
        """Check the gains; `where` names the section in errors."""
        for name in ("stiffness_N_per_m", "rotational_stiffness_Nm_per_rad", "damping_ratio"):
            scenario_number(f"{where}.{name}", getattr(self, name), positive=True)
        for name in ("null_space_stiffness_Nm_per_rad", "force_proportional_gain", "force_integral_gain_per_s"):
            scenario_number(f"{where}.{name}", getattr(self, name), non_negative=True)
