"""Checks of a model file's XML before Drake's parser sees it (URDF and SDFormat).

Drake lets some hostile numbers through: a NaN or inf in an origin or axis raises a bare
`ValueError`, a lower limit above the upper one (or a negative velocity limit) aborts with
`SystemExit`, and a negative mass or a non-physical inertia is replaced by Drake's own values
with a warning, so that the simulated arm is not the file's. `check_model` refuses all of these
first, each with one line `<link or joint>: <field>: <reason>` (`ModelProblem`, which
`kernel_drake.robot.model_file` prefixes with the file):

* every number Drake reads (origins and poses, axes, limits, dynamics, masses, inertias, drives,
  geometry sizes, colours) is the right count of finite decimal numbers, at most
  `MAX_MAGNITUDE` (joint limits excepted); axes are directions; lower limit ≤ upper limit;
* a given inertial has mass > 0 (or exactly zero mass and zero inertia: a massless link) and a
  physically valid rotational inertia: symmetric positive semi-definite, its principal moments
  satisfying the triangle inequality (within `INERTIA_RTOL` of the largest moment); the exception
  is a link welded to the world (the root and what fixed joints attach to it), which cannot move:
  mass 0 with a non-zero inertia (a common way to mark a fixed base in models written for other
  simulators) is let through and returned by `check_model`, whose caller drops the inertia;
* the kinematic tree: at most `MAX_LINKS` links and joints, every joint's parent and child
  exist, no link is the child of two joints, no cycle (a walk with a visited set);
* SDFormat `<include>` is refused (Drake would read another file, unchecked and unbounded).

`kernel_drake.robot.model_file` bounds the files themselves (the model, its meshes), reads each once
and refuses what no check should have to see (a DTD, other encodings, namespace tricks).
"""

from __future__ import annotations

import math
import re
import sys
import xml.etree.ElementTree as ET

import numpy as np

from kernel_drake.config import excerpt

MAX_LINKS = 1000  # links, and joints, of one model
MAX_MAGNITUDE = 1e9  # |number| of a length, angle, mass, inertia, size, gain (SI units)
MIN_AXIS_NORM = 1e-6
MIN_MESH_SCALE = 1e-8
INERTIA_RTOL = 1e-9

DRAKE = "{http://drake.mit.edu}"
MOMENTS = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")


class ModelProblem(ValueError):
    """One thing wrong with the model: `<owner>: <field>: <reason>` (without the file)."""


# -- numbers --------------------------------------------------------------------------------------


def _any(v):
    return None


def _non_negative(v):
    return None if min(v) >= 0 else "must not be negative"


def _positive(v):
    return None if min(v) > 0 else "must be positive"


def _unit(v):
    return None if min(v) >= 0 and max(v) <= 1 else "must be within [0, 1]"


def _direction(v):
    norm = math.sqrt(sum(x * x for x in v))
    return None if norm >= MIN_AXIS_NORM else f"is the zero vector (norm {norm:.3g}): an axis needs a direction"


def _scale(v):
    return None if min(abs(x) for x in v) >= MIN_MESH_SCALE else f"has a factor below {MIN_MESH_SCALE:g} in magnitude"


def _limit(v):  # a joint limit: any finite number, not bounded by MAX_MAGNITUDE
    return None


def _limit_non_negative(v):
    return _non_negative(v)


_UNBOUNDED = (_limit, _limit_non_negative)


def numbers(text: str, counts: tuple, rule=_any) -> list[float]:
    """The finite decimal numbers of `text`, as many as one of `counts`, that pass `rule`;
    ModelProblem with the reason otherwise. Decimal only: no NaN, inf, hex or `1_0`; no
    subnormal number (Drake's inertia arithmetic overflows on them)."""
    tokens = text.split()
    if len(tokens) not in counts:
        wanted = " or ".join(str(c) for c in counts if c)
        raise ModelProblem(f"{excerpt(text)} is not {wanted} number{'' if counts == (1,) else 's'}")
    values = []
    for token in tokens:
        value = float(token) if _NUMBER.fullmatch(token) else math.nan
        if not math.isfinite(value):
            raise ModelProblem(f"{excerpt(token)} is not a finite number")
        if rule not in _UNBOUNDED and abs(value) > MAX_MAGNITUDE:
            raise ModelProblem(f"{excerpt(token)} is out of range (at most {MAX_MAGNITUDE:g} in magnitude)")
        if 0 < abs(value) < sys.float_info.min:
            raise ModelProblem(f"{excerpt(token)} is subnormal (below {sys.float_info.min:.3g} in magnitude)")
        values.append(value)
    reason = rule(values) if values else None
    if reason:
        raise ModelProblem(f"{excerpt(text)} {reason}")
    return values


def _name(tag: str) -> str:
    return tag.replace(DRAKE, "drake:")


def owner_name(element: ET.Element) -> str:
    """`link 'link5'`, `joint 'joint3'`: the owner of a field as the messages name it."""
    return f"{_name(element.tag)} {excerpt(element.get('name') or '')}"


def _check_fields(owner: ET.Element, fields, *, in_text: bool) -> dict:
    """Check `fields` ((element path, attribute or "" for the text, counts, rule)) of `owner`;
    {(path, attribute): values} of the first element of each (the one Drake reads)."""
    found = {}
    for at, attribute, counts, rule in fields:
        for element in owner.findall(at) if at else [owner]:
            text = (element.text or "") if in_text else element.get(attribute)
            if text is None:
                continue
            try:
                values = numbers(text, counts, rule)
            except ModelProblem as problem:
                field = "/".join(p for p in (at, "" if attribute == "value" else attribute) if p)
                raise ModelProblem(f"{owner_name(owner)}: {_name(field)}: {problem}") from None
            found.setdefault((at, attribute), values)
    return found


def _pose(at: str, *, in_text: bool) -> tuple:
    if in_text:
        return ((at, "", (0, 6, 7), _any),)  # SDFormat: empty is the identity; 7 with quaternions
    return ((at, "xyz", (3,), _any), (at, "rpy", (3,), _any))


def _geometry(at: str, *, in_text: bool) -> tuple:
    """Sizes of the shapes Drake reads under `at` (URDF attributes, SDFormat elements)."""
    shapes = {
        "box": (("size", 3),),
        "cylinder": (("radius", 1), ("length", 1)),
        "sphere": (("radius", 1),),
        "capsule": (("radius", 1), ("length", 1)),
        f"{DRAKE}capsule": (("radius", 1), ("length", 1)),
        f"{DRAKE}ellipsoid": (("radii", 3),) if in_text else (("a", 1), ("b", 1), ("c", 1)),
    }
    fields = []
    for shape, sizes in shapes.items():
        for size, count in sizes:
            path, attribute = (f"{at}/{shape}/{size}", "") if in_text else (f"{at}/{shape}", size)
            fields.append((path, attribute, (count,), _positive))
    scale = (f"{at}/mesh/scale", "") if in_text else (f"{at}/mesh", "scale")
    return (*fields, (*scale, (1, 3), _scale))


_URDF_LINK = (
    *_pose("inertial/origin", in_text=False),
    ("inertial/mass", "value", (1,), _any),  # its sign: with the inertia
    *[("inertial/inertia", moment, (1,), _any) for moment in MOMENTS],
    *_pose("visual/origin", in_text=False),
    *_geometry("visual/geometry", in_text=False),
    ("visual/material/color", "rgba", (4,), _unit),
)
_URDF_JOINT = (
    *_pose("origin", in_text=False),
    ("axis", "xyz", (3,), _direction),
    ("limit", "lower", (1,), _limit),
    ("limit", "upper", (1,), _limit),
    ("limit", "effort", (1,), _limit_non_negative),
    ("limit", "velocity", (1,), _limit_non_negative),
    ("limit", f"{DRAKE}acceleration", (1,), _limit_non_negative),
    ("dynamics", "damping", (1,), _non_negative),
    ("dynamics", "friction", (1,), _non_negative),
    ("mimic", "multiplier", (1,), _any),
    ("mimic", "offset", (1,), _any),
)
_URDF_OTHER = {
    "transmission": (
        (f"actuator/{DRAKE}rotor_inertia", "value", (1,), _non_negative),
        (f"actuator/{DRAKE}gear_ratio", "value", (1,), _non_negative),
    ),
    "frame": _pose("", in_text=False),
    "material": (("color", "rgba", (4,), _unit),),
}
_SDF_AXIS = tuple(
    field
    for axis in ("axis", "axis2")
    for field in (
        (f"{axis}/xyz", "", (3,), _direction),
        (f"{axis}/limit/lower", "", (1,), _limit),
        (f"{axis}/limit/upper", "", (1,), _limit),
        (f"{axis}/limit/effort", "", (1,), _limit),  # SDFormat: negative = unlimited
        (f"{axis}/limit/velocity", "", (1,), _limit),
        (f"{axis}/limit/{DRAKE}acceleration", "", (1,), _limit_non_negative),
        (f"{axis}/dynamics/damping", "", (1,), _non_negative),
        (f"{axis}/dynamics/friction", "", (1,), _non_negative),
        (f"{axis}/dynamics/spring_reference", "", (1,), _any),
        (f"{axis}/dynamics/spring_stiffness", "", (1,), _non_negative),
    )
)
_SDF_LINK = (
    *_pose("pose", in_text=True),
    *_pose("inertial/pose", in_text=True),
    ("inertial/mass", "", (1,), _any),
    *[(f"inertial/inertia/{moment}", "", (1,), _any) for moment in MOMENTS],
    *_pose("visual/pose", in_text=True),
    *_geometry("visual/geometry", in_text=True),
    *[(f"visual/material/{colour}", "", (3, 4), _unit) for colour in ("ambient", "diffuse", "specular", "emissive")],
)
_SDF_JOINT = (
    *_pose("pose", in_text=True),
    *_SDF_AXIS,
    (f"{DRAKE}rotor_inertia", "", (1,), _non_negative),
    (f"{DRAKE}gear_ratio", "", (1,), _non_negative),
)


def _check_limits(joint: ET.Element, found: dict, lower_key, upper_key) -> None:
    lower, upper = found.get(lower_key, [-math.inf])[0], found.get(upper_key, [math.inf])[0]
    if lower > upper:
        field = lower_key[0].rsplit("/", 1)[0] if lower_key[1] == "" else "limit"
        raise ModelProblem(f"{owner_name(joint)}: {field}: lower limit {lower:g} is above the upper limit {upper:g}")


# -- inertias -------------------------------------------------------------------------------------


def _massless_with_inertia(mass: float, entries: dict) -> bool:
    return mass == 0 and any(entries[m] != 0 for m in MOMENTS)


def _check_inertia(link: ET.Element, mass: float, entries: dict) -> None:
    """Mass > 0 (or zero mass with zero inertia) and a physically valid rotational inertia."""
    inertia = np.array(
        [
            [entries["ixx"], entries["ixy"], entries["ixz"]],
            [entries["ixy"], entries["iyy"], entries["iyz"]],
            [entries["ixz"], entries["iyz"], entries["izz"]],
        ]
    )
    owner = owner_name(link)
    if mass < 0 or (mass == 0 and inertia.any()):
        what = "must be positive" if mass < 0 else "is zero with a non-zero inertia (a massless link has zero inertia)"
        raise ModelProblem(f"{owner}: inertial/mass: {mass:g} {what}")
    for moment in ("ixx", "iyy", "izz"):
        if entries[moment] < 0:
            raise ModelProblem(f"{owner}: inertial/inertia/{moment}: {entries[moment]:g} must not be negative")
    principal = np.linalg.eigvalsh(inertia)  # ascending
    tolerance = INERTIA_RTOL * float(np.abs(principal).max())
    moments = ", ".join(f"{m:.6g}" for m in principal)
    if principal[0] < -tolerance:
        raise ModelProblem(f"{owner}: inertial/inertia: not positive semi-definite (principal moments {moments})")
    if principal[0] + principal[1] < principal[2] - tolerance:
        raise ModelProblem(
            f"{owner}: inertial/inertia: principal moments {moments} violate the triangle inequality "
            "(the largest exceeds the sum of the other two)"
        )


# -- the kinematic tree ---------------------------------------------------------------------------


def _unique_links(model: ET.Element) -> dict:
    links = {}
    for link in model.findall("link"):
        name = link.get("name")
        if name in links:
            raise ModelProblem(f"{owner_name(link)}: name: defined twice")
        links[name] = link
    if len(links) > MAX_LINKS or len(model.findall("joint")) > MAX_LINKS:
        raise ModelProblem(
            f"{owner_name(model)}: {len(links)} links and {len(model.findall('joint'))} joints: "
            f"at most {MAX_LINKS} of each are supported"
        )
    return links


def _check_tree(links, edges) -> None:
    """`edges`: (joint, parent link or "world", child link) of joints between links that exist.
    No link is the child of two joints; walking from any link towards the root ends."""
    parent_of = {}
    for joint, parent, child in edges:
        if child in parent_of:
            raise ModelProblem(
                f"{owner_name(joint)}: child: link {excerpt(child)} is already the child of "
                f"{owner_name(parent_of[child][0])}: a closed chain (only trees are supported)"
            )
        parent_of[child] = (joint, parent)
    reaches_root = set()
    for start in parent_of:
        walked, link = {}, start
        while link in parent_of and link not in reaches_root:
            if link in walked:
                names = [excerpt(name) for name in walked]
                cycle = ", ".join(names[:5]) + (", …" if len(names) > 5 else "")
                raise ModelProblem(
                    f"{owner_name(parent_of[link][0])}: child: the joints form a cycle through links {cycle}"
                )
            walked[link] = True
            link = parent_of[link][1]
        reaches_root.update(walked)


def welded_to_world(links, edges, fixed) -> set:
    """The links that cannot move: the roots of the tree (the arm's loader welds its base to the
    world), "world" itself, and every link that fixed joints attach to one of them. `edges` as for
    `_check_tree`; `fixed`: the joints (elements) that are welds."""
    children = {child for _, _, child in edges}
    welded = {name for name in links if name not in children} | {"world"}
    grown = True
    while grown:
        grown = False
        for joint, parent, child in edges:
            if joint in fixed and parent in welded and child not in welded:
                welded.add(child)
                grown = True
    return welded


def _check_masses(pending, links, edges, fixed) -> list:
    """`pending`: (link, mass, entries) of the inertials with mass 0 and a non-zero inertia: those
    of links welded to the world are returned, any other is refused (`_check_inertia`)."""
    welded, let_through = welded_to_world(links, edges, fixed), []
    for link, mass, entries in pending:
        if link.get("name") in welded:
            let_through.append(link)
        else:
            _check_inertia(link, mass, entries)
    return let_through


def _joint_end(joint: ET.Element, end: str, *, in_text: bool) -> str:
    element = joint.find(end)
    name = None if element is None else (element.text or "").strip() if in_text else element.get("link")
    if not name:
        raise ModelProblem(f"{owner_name(joint)}: {end}: missing")
    return name


# -- the formats ----------------------------------------------------------------------------------


def _check_urdf(robot: ET.Element) -> list:
    links, pending = _unique_links(robot), []
    for link in links.values():
        found = _check_fields(link, _URDF_LINK, in_text=False)
        if link.find("inertial") is not None:  # URDF's defaults: zero mass, zero inertia
            entries = {m: found.get(("inertial/inertia", m), [0.0])[0] for m in MOMENTS}
            mass = found.get(("inertial/mass", "value"), [0.0])[0]
            if _massless_with_inertia(mass, entries):
                pending.append((link, mass, entries))
            else:
                _check_inertia(link, mass, entries)
    edges = []
    for joint in robot.findall("joint"):
        found = _check_fields(joint, _URDF_JOINT, in_text=False)
        _check_limits(joint, found, ("limit", "lower"), ("limit", "upper"))
        parent, child = (_joint_end(joint, end, in_text=False) for end in ("parent", "child"))
        for end, name in (("parent", parent), ("child", child)):
            if name not in links and not (end == "parent" and name == "world"):
                raise ModelProblem(f"{owner_name(joint)}: {end}: no link {excerpt(name)}")
        edges.append((joint, parent, child))
    _check_tree(links, edges)
    for tag, fields in _URDF_OTHER.items():
        for element in robot.findall(tag):
            _check_fields(element, fields, in_text=False)
    fixed = {joint for joint, _, _ in edges if joint.get("type") == "fixed"}
    return _check_masses(pending, links, edges, fixed)


def _check_sdf_model(model: ET.Element) -> list:
    links, pending = _unique_links(model), []
    _check_fields(model, _pose("pose", in_text=True), in_text=True)
    for link in links.values():
        found = _check_fields(link, _SDF_LINK, in_text=True)
        if link.find("inertial") is not None:  # SDFormat's defaults: 1 kg, unit moments
            entries = {
                m: found.get((f"inertial/inertia/{m}", ""), [1.0 if m in ("ixx", "iyy", "izz") else 0.0])[0]
                for m in MOMENTS
            }
            mass = found.get(("inertial/mass", ""), [1.0])[0]
            if _massless_with_inertia(mass, entries):
                pending.append((link, mass, entries))
            else:
                _check_inertia(link, mass, entries)
    frames = {frame.get("name") for frame in model.findall("frame")}
    for frame in model.findall("frame"):
        _check_fields(frame, _pose("pose", in_text=True), in_text=True)
    edges = []
    for joint in model.findall("joint"):
        found = _check_fields(joint, _SDF_JOINT, in_text=True)
        for axis in ("axis", "axis2"):
            _check_limits(joint, found, (f"{axis}/limit/lower", ""), (f"{axis}/limit/upper", ""))
        parent, child = (_joint_end(joint, end, in_text=True) for end in ("parent", "child"))
        for end, name in (("parent", parent), ("child", child)):
            if name not in links and name not in frames and name != "world" and "::" not in name:
                raise ModelProblem(f"{owner_name(joint)}: {end}: no link or frame {excerpt(name)}")
        if child in links:  # frames and nested models' links are Drake's to resolve
            edges.append((joint, parent if parent in links else "world", child))
    _check_tree(links, edges)
    fixed = {joint for joint, _, _ in edges if joint.get("type") == "fixed"}
    return _check_masses(pending, links, edges, fixed)


def check_model(root: ET.Element, file_type: str) -> list:
    """Every check of the module docstring on a URDF (`robot`) or SDFormat (`sdf`) tree; returns the
    links welded to the world whose mass is 0 with a non-zero inertia (harmless: they cannot move)."""
    if file_type == "urdf":
        return _check_urdf(root)
    if root.find(".//include") is not None:
        raise ModelProblem("include: not supported (Drake would read another file, unchecked): merge it into this one")
    return [link for model in root.iter("model") for link in _check_sdf_model(model)]
