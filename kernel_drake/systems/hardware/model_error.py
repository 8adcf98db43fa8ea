"""Model error: the servo's internal model of the arm differs from the plant it drives.

`model_arm(...)` loads a second copy of the arm (a stand-alone plant, `kernel_drake.robot.arm.load_arm`)
and sets, in its context, every moving link's spatial inertia perturbed within physical bounds:

    m' = m·(1 + u_m),   p_BoBcm' = p_BoBcm + δ,   I_Bcm' = (1 + u_m)(1 + u_I)·I_Bcm

u_m ~ U(−b_m, b_m) (or the explicit `mass_error` of that link), δ uniform in a ball of radius
b_c (m), u_I ~ U(−b_I, b_I); all bounds < 1, so every mass and central inertia stays positive
and the triangle inequality holds (a positive multiple of a valid central inertia is valid).
The servo computes gravity, Ī, Jacobians and feedforward from that context (its gains too).

`add_payload(...)` puts the unmodelled payload, a point mass, on the tool body of the *true*
plant (in the simulation's context): the servo does not know it; the sensor beyond which it
sits reads its weight (the tare removes the nominal model's weight only).
"""

import numpy as np
from pydrake.multibody.tree import RotationalInertia, SpatialInertia, UnitInertia

from kernel_drake.robot.arm import Arm, load_arm


def moving_links(arm: Arm) -> list:
    """The bodies of the arm beyond its base, with mass, in body-index order."""
    plant, base = arm.plant, arm.base_frame.body().index()
    bodies = [plant.get_body(i) for i in plant.GetBodyIndices(arm.model_instance)]
    return [b for b in bodies if b.index() != base and b.default_mass() > 0]


def perturbed_inertia(M: SpatialInertia, mass_error: float, com_offset_m, inertia_error: float) -> SpatialInertia:
    """M (about Bo, in B) with mass × (1+mass_error), CoM moved by com_offset_m, central inertia
    × (1+mass_error)(1+inertia_error)."""
    m, p = M.get_mass(), M.get_com()
    I_cm = M.Shift(p).CalcRotationalInertia().CopyToFullMatrix3()
    scale = (1.0 + mass_error) * (1.0 + inertia_error)
    I_new = RotationalInertia(*np.diag(I_cm * scale), I_cm[0, 1] * scale, I_cm[0, 2] * scale, I_cm[1, 2] * scale)
    return SpatialInertia.MakeFromCentralInertia(m * (1.0 + mass_error), p + np.asarray(com_offset_m), I_new)


def draw_errors(arm: Arm, config, seed: int) -> dict:
    """{link name: (mass error, CoM offset (3, m), inertia error)} for `config` (ModelErrorConfig)."""
    rng = np.random.default_rng([seed, 1])
    errors = {}
    for body in moving_links(arm):
        u_m = rng.uniform(-1.0, 1.0) * config.mass_error_bound
        direction = rng.normal(size=3)
        radius = config.com_error_bound_m * rng.uniform() ** (1.0 / 3.0)  # uniform in the ball
        u_I = rng.uniform(-1.0, 1.0) * config.inertia_error_bound
        delta = radius * direction / np.linalg.norm(direction)
        errors[body.name()] = (float(config.mass_error.get(body.name(), u_m)), delta, float(u_I))
    return errors


def unknown_links(arm: Arm, config) -> list[str]:
    """The links named in `config.mass_error` that are not moving links of the arm."""
    names = {b.name() for b in moving_links(arm)}
    return [name for name in config.mass_error if name not in names]


def model_arm(arm_config, config, seed: int) -> tuple[Arm, dict]:
    """The servo's model: the arm of `arm_config` (ArmConfig) with the errors of `config` set in
    its context; returns it and the errors applied (`draw_errors`)."""
    model = load_arm(**arm_config.model_arguments())
    errors = draw_errors(model, config, seed)
    for body in moving_links(model):
        mass_error, offset, inertia_error = errors[body.name()]
        M = perturbed_inertia(body.default_spatial_inertia(), mass_error, offset, inertia_error)
        body.SetSpatialInertiaInBodyFrame(model.context, M)
    return model, errors


def add_payload(arm: Arm, plant_context, config) -> None:
    """The payload point mass on the tool body of the true plant, in `plant_context`."""
    if not config.payload_kg:
        return
    body = arm.last_body
    point_T = np.asarray(config.payload_point_m, float) if config.payload_point_m else np.zeros(3)
    p_BP = arm.tool_frame.GetFixedPoseInBodyFrame().multiply(point_T)
    M = body.CalcSpatialInertiaInBodyFrame(plant_context)
    M += SpatialInertia(config.payload_kg, p_BP, UnitInertia.PointMass(p_BP))
    body.SetSpatialInertiaInBodyFrame(plant_context, M)
