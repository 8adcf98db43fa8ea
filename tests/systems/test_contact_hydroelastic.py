"""The hydroelastic analytic check: a soft sphere (the project's `ContactMaterial` with a hydroelastic
modulus, as a tool tip gets it) pressed into a rigid half-space, Drake's force against the closed form.

Drake's pressure field of a compliant sphere of radius R and modulus E is p(r) = E·(1 − r/R), r the
distance from its centre (Drake's `MakeSpherePressureField`, margin 0), on a tetrahedral mesh
(piecewise linear, refined by the resolution hint). Pressed by d into a rigid half-space, the contact
surface is the disk at the plane, h = R − d from the centre, of radius a = √(R² − h²):

    F = ∫₀ᵃ E·(1 − √(h² + ρ²)/R)·2πρ dρ = π·E·[(R² − h²) − 2(R³ − h³)/(3R)] = π·E·d²·(1 − 2d/(3R)).

At rest (no normal velocity) Hunt–Crossley's factor (1 + d·v) is 1: the continuous plant's
ContactResults give this integral over the mesh's contact polygons."""

import itertools

import numpy as np
import pytest
from pydrake.geometry import AddContactMaterial, AddRigidHydroelasticProperties, Box, ProximityProperties, Sphere
from pydrake.math import RigidTransform
from pydrake.multibody.plant import AddMultibodyPlant, CoulombFriction, MultibodyPlantConfig
from pydrake.multibody.tree import SpatialInertia
from pydrake.systems.framework import DiagramBuilder

from kernel_drake.systems.contact import ContactMaterial

RADIUS_M, MODULUS_PA = 0.005, 1e7


def closed_form_N(d_m: float) -> float:
    """F(d) of the module docstring (N)."""
    return np.pi * MODULUS_PA * d_m**2 * (1 - 2 * d_m / (3 * RADIUS_M))


def hydroelastic_force_N(d_m: float, resolution_hint_m: float) -> float:
    """The normal force (N) of Drake's hydroelastic model on the sphere pressed d_m into the ground."""
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(MultibodyPlantConfig(time_step=0.0, contact_model="hydroelastic"), builder)
    ball = plant.AddRigidBody("ball", SpatialInertia.SolidSphereWithMass(0.1, RADIUS_M))
    material = ContactMaterial(hydroelastic_modulus_Pa=MODULUS_PA, resolution_hint_m=resolution_hint_m)
    plant.RegisterCollisionGeometry(ball, RigidTransform(), Sphere(RADIUS_M), "ball", material.properties())
    ground = ProximityProperties()
    AddRigidHydroelasticProperties(0.01, ground)
    AddContactMaterial(dissipation=0.0, point_stiffness=1e6, friction=CoulombFriction(0.5, 0.5), properties=ground)
    plant.RegisterCollisionGeometry(plant.world_body(), RigidTransform([0, 0, -0.05]), Box(0.1, 0.1, 0.1), "ground",
                                    ground)  # fmt: skip
    plant.Finalize()
    diagram = builder.Build()
    context = plant.GetMyMutableContextFromRoot(diagram.CreateDefaultContext())
    plant.SetFreeBodyPose(context, ball, RigidTransform([0, 0, RADIUS_M - d_m]))
    results = plant.get_contact_results_output_port().Eval(context)
    assert results.num_hydroelastic_contacts() == 1 and results.num_point_pair_contacts() == 0
    return results.hydroelastic_contact_info(0).F_Ac_W().translational()[2]


@pytest.mark.parametrize("d_m", [5e-4, 1e-3])
def test_sphere_into_half_space_within_five_percent_of_the_closed_form(d_m):
    """A mesh of R/10 (hint 0.5 mm): measured −3.2 % at 0.5 mm, −1.6 % at 1 mm."""
    F, expected = hydroelastic_force_N(d_m, RADIUS_M / 10), closed_form_N(d_m)
    assert abs(F / expected - 1) <= 0.05, f"d = {1e3 * d_m} mm: {F:.4g} N against {expected:.4g} N"


def test_the_mesh_converges_to_the_closed_form():
    """The piecewise-linear field under-reads near the surface (the boundary vertices hold p = 0): the
    error falls as the mesh is refined (−71 %, −23 %, −6.1 %, −1.6 % at hints R, R/2, R/5, R/10, d = 1 mm)."""
    errors = [abs(hydroelastic_force_N(1e-3, RADIUS_M / k) / closed_form_N(1e-3) - 1) for k in (1, 2, 5, 10)]
    assert all(later < earlier for earlier, later in itertools.pairwise(errors)), errors
    assert errors[-1] < 0.02, errors
