"""Procedural serial revolute arms of n ≥ 7 joints, as URDF: models for tests and scaling studies.

`serial_arm_urdf(n)` writes the model as text; `write_serial_arm(folder, n)` writes it to
`folder/serial_<n>dof.urdf` for `kernel_drake.robot.arm.load_arm` / `add_arm`.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

GRAVITY_M_PER_S2 = 9.81
SENSOR_MASS_KG = 0.4


def _effort_limits(lengths, masses) -> list[float]:
    """2.5× the worst-case static gravity torque of each joint (every outboard mass at full
    outstretch), at least 5 N·m."""
    n = len(masses)
    reach = np.cumsum(lengths)
    effort = []
    for i in range(n):
        inboard = reach[i - 1] if i > 0 else 0.0
        torque = sum(masses[k] * GRAVITY_M_PER_S2 * max(reach[k] - lengths[k] / 2 - inboard, 0.0) for k in range(i, n))
        torque += SENSOR_MASS_KG * GRAVITY_M_PER_S2 * max(reach[n - 2] - inboard, 0.0)
        effort.append(max(5.0, round(2.5 * torque, 1)))
    return effort


def _cylinder(m, r, L, along) -> str:
    """Inertial and visual of a solid cylinder of mass m (kg), radius r and length L (m) that starts
    at the link frame and extends along its x or z axis."""
    axial, transverse = m * r * r / 2, m * (3 * r * r + L * L) / 12
    ixx, iyy, izz = (axial, transverse, transverse) if along == "x" else (transverse, transverse, axial)
    origin = f"{L / 2:.4f} 0 0" if along == "x" else f"0 0 {L / 2:.4f}"
    rpy = "0 1.5707963 0" if along == "x" else "0 0 0"
    return (
        f'    <inertial>\n      <origin xyz="{origin}"/>\n      <mass value="{m:.4f}"/>\n'
        f'      <inertia ixx="{ixx:.6g}" ixy="0" ixz="0" iyy="{iyy:.6g}" iyz="0" izz="{izz:.6g}"/>\n'
        f'    </inertial>\n    <visual>\n      <origin xyz="{origin}" rpy="{rpy}"/>\n'
        f'      <geometry><cylinder radius="{r:.4f}" length="{L:.4f}"/></geometry>\n    </visual>\n'
    )


def _links(masses, radii, lengths) -> list[str]:
    n = len(masses)
    parts = ['  <link name="base_link">\n' + _cylinder(10.0, 0.07, 0.08, "z") + "  </link>\n"]
    for i in range(n):
        body = _cylinder(masses[i], radii[i], lengths[i], "z" if i == 0 else "x")
        parts.append(f'  <link name="link{i + 1}">\n' + body + "  </link>\n")
    parts.append('  <link name="ft_sensor_link">\n' + _cylinder(SENSOR_MASS_KG, 0.03, 0.04, "z") + "  </link>\n")
    return parts


def _joint_origin(i: int, n: int, lengths) -> str:
    if i == 0 or i == n - 1:  # at the base; the last one at the sensor, which sits at the end of link n-1
        return "0 0 0"
    if i == 1:
        return f"0 0 {lengths[0]:.4f}"
    return f"{lengths[i - 1]:.4f} 0 0"


def _joints(axes, lengths, effort) -> list[str]:
    n = len(axes)
    parts = []
    for i in range(n):
        parent = "base_link" if i == 0 else ("ft_sensor_link" if i == n - 1 else f"link{i}")
        base_joint = i < 3
        parts.append(
            f'  <joint name="joint{i + 1}" type="revolute">\n    <parent link="{parent}"/><child link="link{i + 1}"/>\n'
            f'    <origin xyz="{_joint_origin(i, n, lengths)}"/><axis xyz="{axes[i]}"/>\n'
            f'    <limit lower="-2.9" upper="2.9" effort="{effort[i]:g}" velocity="{3.7 if base_joint else 6.0}"/>\n'
            f'    <dynamics damping="{1.0 if base_joint else 0.2}"/>\n  </joint>\n'
        )
        if i == n - 2:
            parts.append(
                f'  <joint name="ft_sensor" type="fixed">\n    <parent link="link{n - 1}"/>'
                f'<child link="ft_sensor_link"/>\n    <origin xyz="{lengths[n - 2]:.4f} 0 0"/>\n  </joint>\n'
            )
    return parts


def _transmissions(n: int) -> list[str]:
    """Drives as the paper arm's: rotor inertia and gear ratio (reflected inertia r·N²)."""
    parts = []
    for i in range(n):
        rotor, ratio = (2.6e-5, 120) if i < 2 else ((6.6e-6, 100) if i < 3 else (4.0e-6, 100))
        parts.append(
            f'  <transmission name="drive{i + 1}">\n    <type>transmission_interface/SimpleTransmission</type>\n'
            f'    <joint name="joint{i + 1}"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>\n'
            f'    <actuator name="motor{i + 1}"><drake:rotor_inertia value="{rotor:g}"/>'
            f'<drake:gear_ratio value="{ratio}"/></actuator>\n  </transmission>\n'
        )
    return parts


def serial_arm_urdf(n: int) -> str:
    """A plausible serial revolute arm of n joints (n ≥ 7), in the style of models/vs6354b_7dof.urdf.

    Joint 1 turns about z at the base of a vertical column; joints 2..n cycle through the axes
    y (pitch), x (roll), z (yaw) of links that extend along +x; link lengths fall from 0.25 m to
    0.1 m (the last one, to the tool point), masses from 5 kg to 0.3 kg toward the tip (solid
    cylinders). An `ft_sensor` weld sits before the last joint (its child body carries the last
    joint's stator), a `tool` frame at the tip. Drives: rotor inertia and gear ratio (reflected
    inertia r·N²) as the paper arm's. Effort limits: 2.5× the worst-case gravity torque, ≥ 5 N·m.
    """
    if n < 7:
        raise ValueError(f"a serial arm with a redundant kernel needs n ≥ 7 joints, got {n}")
    axes = ["0 0 1"] + [("0 1 0", "1 0 0", "0 0 1")[(i - 1) % 3] for i in range(1, n)]
    lengths = [0.1, *np.linspace(0.25, 0.1, n - 1)]
    masses = [max(0.3, 5.0 * 0.72**i) for i in range(n)]
    radii = [max(0.02, 0.06 * 0.88**i) for i in range(n)]
    parts = [
        f'<?xml version="1.0"?>\n<!-- A procedural {n}-joint serial arm (kernel_drake.robot.serial_arm). -->\n'
        f'<robot name="serial_{n}dof" xmlns:drake="http://drake.mit.edu">\n',
        *_links(masses, radii, lengths),
        *_joints(axes, lengths, _effort_limits(lengths, masses)),
        f'  <frame name="tool" link="link{n}" xyz="{lengths[-1]:.4f} 0 0" rpy="0 0 0"/>\n',
        *_transmissions(n),
        "</robot>\n",
    ]
    return "".join(parts)


def write_serial_arm(folder, n: int) -> Path:
    """Write `serial_arm_urdf(n)` to `folder/serial_<n>dof.urdf` (folder created if needed); its path."""
    path = Path(folder) / f"serial_{n}dof.urdf"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(serial_arm_urdf(n))
    return path
