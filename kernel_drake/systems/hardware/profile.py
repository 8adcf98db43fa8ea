"""The `realistic` hardware profile: magnitudes from published ranges for this arm class.

Harmonic-drive joints, a 6-axis strain-gauge F/T sensor of the ATI Mini45 class, a 1 kHz servo
with digital drives. Every range and its source is in models/README.md ("Realistic hardware
profile"); the numbers were fixed from those sources before any comparison with the paper and
are not tuned to it. `realistic(config, arm)` turns `hardware: {profile: realistic, seed: S}`
into the explicit fields (one seeded draw per joint or component where a range is given), so
the rest of the code only knows explicit fields; `only` keeps some parts and leaves the others
ideal (the one-at-a-time ablation).
"""

import dataclasses

import numpy as np

from kernel_drake.systems.hardware.config import (
    ActuatorConfig,
    EncoderConfig,
    FrictionConfig,
    HardwareConfig,
    ModelErrorConfig,
    SensorImperfectionsConfig,
)

# -- the numbers (models/README.md gives the source of each) ---------------------------------------
MASS_ERROR_BOUND = 0.10  # CAD/catalogue link masses vs identified: ±10 %
COM_ERROR_BOUND_M = 0.005  # CoM within 5 mm
INERTIA_ERROR_BOUND = 0.20  # central inertia ±20 %
PAYLOAD_KG = (0.0, 0.05)  # cables and connector beyond the sensor, not in the model (an assumption)
COULOMB_FRACTION = (0.02, 0.05)  # joint-side Coulomb friction / rated (effort-limit) torque
STRIBECK_FRACTION = (0.2, 0.5)  # breakaway excess over Coulomb / Coulomb
STRIBECK_VELOCITY_RAD_PER_S = 0.05  # joint side
LATENCY_SAMPLES = (1, 2)  # F/T sample to servo: 1-2 ms at 1 kHz (filter + bus)
FT_RESOLUTION = (1 / 376, 1 / 376, 1 / 376, 1 / 8, 1 / 8, 1 / 8)  # N·m, N: Mini45 SI-290-10 class
FT_NOISE_FRACTION = 0.5  # noise σ / resolution
FT_DRIFT_PER_SQRT_S = (2e-4, 2e-4, 2e-4, 0.01, 0.01, 0.01)  # N·m/√s, N/√s: strain-gauge drift
DRIVE_DELAY_SAMPLES = 1  # command to drive: one bus cycle
CURRENT_LOOP_BANDWIDTH_HZ = (1000.0, 2000.0)  # τ = 1/(2π f)
TORQUE_COMMAND_PER_RATED = 1e-3  # CiA 402 target torque (0x6071): INT16 in 0.1 % of rated torque
ENCODER_BITS = (17, 20)  # motor-side single-turn resolution, × gear ratio at the joint


def _uniform(rng, bounds, size=None):
    return rng.uniform(bounds[0], bounds[1], size=size)


def _gear_ratios(arm) -> np.ndarray:
    ratios = np.ones(arm.n)
    for index in arm.plant.GetJointActuatorIndices():
        actuator = arm.plant.get_joint_actuator(index)
        ratios[actuator.joint().velocity_start()] = actuator.default_gear_ratio() or 1.0
    return ratios


def _effort(arm) -> np.ndarray:
    effort = arm.effort_limit_Nm
    return np.where(np.isfinite(effort), effort, 0.0)


def parts(arm, seed: int, scale: float = 1.0) -> dict:
    """Every part of the profile for `arm`, drawn with `seed`, magnitudes × `scale`: {part: its config}."""
    rng = np.random.default_rng([seed, 0])
    n, effort, s = arm.n, _effort(arm), scale
    coulomb = effort * _uniform(rng, COULOMB_FRACTION, n)
    stribeck = coulomb * _uniform(rng, STRIBECK_FRACTION, n)
    resolution = np.asarray(FT_RESOLUTION)
    bandwidth_hz = float(_uniform(rng, CURRENT_LOOP_BANDWIDTH_HZ))
    bits = rng.integers(ENCODER_BITS[0], ENCODER_BITS[1] + 1, size=n)
    payload = float(_uniform(rng, PAYLOAD_KG))  # the draws in the order of the first version of the profile
    latency = int(rng.integers(LATENCY_SAMPLES[0], LATENCY_SAMPLES[1] + 1))
    return {
        "model_error": ModelErrorConfig(
            mass_error_bound=min(MASS_ERROR_BOUND * s, 0.9),
            com_error_bound_m=min(COM_ERROR_BOUND_M * s, 0.1),
            inertia_error_bound=min(INERTIA_ERROR_BOUND * s, 0.9),
            payload_kg=payload * s,
        ),
        "friction": FrictionConfig(
            coulomb_Nm=(coulomb * s).tolist(),
            stribeck_Nm=(stribeck * s).tolist(),
            stribeck_velocity_rad_per_s=STRIBECK_VELOCITY_RAD_PER_S,
        ),
        "sensor": SensorImperfectionsConfig(
            latency_samples=round(latency * s),
            bias_drift_per_sqrt_s=(np.asarray(FT_DRIFT_PER_SQRT_S) * s).tolist(),
            noise_std=(FT_NOISE_FRACTION * resolution * s).tolist(),
            resolution=(resolution * s).tolist(),
        ),
        "actuators": ActuatorConfig(
            delay_samples=round(DRIVE_DELAY_SAMPLES * s),
            time_constant_s=s / (2.0 * np.pi * bandwidth_hz),
            torque_resolution_Nm=(TORQUE_COMMAND_PER_RATED * effort * s).tolist(),
        ),
        "encoders": EncoderConfig(
            counts_per_revolution=np.maximum((2.0**bits * _gear_ratios(arm) / s).round(), 4).tolist()
        ),
    }


def explicit(config: HardwareConfig, arm) -> HardwareConfig:
    """`config` with its profile (if any) expanded into explicit fields, `only` applied."""
    if not config.profile:
        return config
    drawn = parts(arm, config.seed, config.scale)
    keep = set(config.only) if config.only else set(drawn)
    chosen = {part: (value if part in keep else type(value)()) for part, value in drawn.items()}
    return dataclasses.replace(config, profile="", only=[], scale=1.0, **chosen)
