"""Reading an arm's model file (URDF or SDFormat) for Drake's parser, third-party ones included.

* *Collision geometry is not loaded.* The simulation has no contact, and Drake cannot use
  `.stl`/`.dae` meshes for collision once a SceneGraph is attached. Every `<collision>` element
  is dropped from the XML before parsing, as are the ROS-only `<safety_controller>` and
  `<calibration>` tags (Drake ignores them with a warning); the rewritten text is parsed from a
  string, with every relative mesh path made absolute against the model file's folder so that
  visuals still resolve. A file that needs none of this is parsed as it is.
* *`package://NAME/…` URIs* resolve through Drake's package map, extended by `package_paths`
  ({NAME: folder}) and by the model's own ancestor folders: one called NAME, or one whose
  `package.xml` declares NAME (the ROS layout: the model lives inside its package).
* The joints' effort limits are read from the file (`<limit effort>`, SDFormat
  `<axis><limit><effort>`), for actuators `kernel_drake.arm` may have to add.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import ModelInstanceIndex


class ArmModelError(ValueError):
    """The model file cannot be used as a serial revolute arm (message names file and reason)."""


DRAKE_XML_NAMESPACE = "http://drake.mit.edu"
ET.register_namespace("drake", DRAKE_XML_NAMESPACE)  # keep `drake:` tags as Drake's parser reads them
# Tags of URDF joints that only ROS uses; Drake warns that it ignores them.
_ROS_ONLY_JOINT_TAGS = ("safety_controller", "calibration")


@dataclass
class ModelFile:
    """What `prepare` learned from the model file."""

    file_type: str  # "urdf", "sdf" or "" (another format: parsed from the file, untouched)
    text: str | None = None  # the rewritten XML, or None to parse the file itself
    effort_limits: dict = field(default_factory=dict)  # joint name -> effort limit (N·m), > 0 only
    packages: set = field(default_factory=set)  # package names that package:// URIs refer to


def _positive_float(text) -> float | None:
    try:
        value = float(text)
    except (TypeError, ValueError):
        return None
    return value if math.isfinite(value) and value > 0 else None


def _absolute(uri: str, folder: Path) -> str:
    """A file path as a file:// URI, relative ones against `folder` (Drake takes no bare paths
    in a model parsed from a string); other URIs (package://, file://) as they are."""
    if not uri or "://" in uri:
        return uri
    return "file://" + str((folder / uri).resolve())


def _package_name(uri: str) -> str | None:
    return uri[len("package://") :].split("/", 1)[0] if uri.startswith("package://") else None


def prepare(path: Path) -> ModelFile:
    """Read the model's XML: effort limits, package names, and (if needed) the rewritten text
    without collision geometry and ROS-only joint tags, relative mesh paths made absolute."""
    try:
        root = ET.parse(path).getroot()
    except (ET.ParseError, OSError, UnicodeDecodeError):
        return ModelFile("")  # let Drake's parser report it (or read a format we do not rewrite)
    folder = path.parent
    changed = False
    model = ModelFile({"robot": "urdf", "sdf": "sdf"}.get(root.tag, ""))
    if not model.file_type:
        return model
    if model.file_type == "urdf":
        for joint in root.iter("joint"):
            limit = joint.find("limit")
            effort = _positive_float(limit.get("effort")) if limit is not None else None
            if effort is not None:
                model.effort_limits[joint.get("name")] = effort
            for tag in _ROS_ONLY_JOINT_TAGS:
                for element in joint.findall(tag):
                    joint.remove(element)
                    changed = True
        for link in root.iter("link"):
            for element in link.findall("collision"):
                link.remove(element)
                changed = True
        for mesh in root.iter("mesh"):
            uri = mesh.get("filename", "")
            model.packages.add(_package_name(uri))
            mesh.set("filename", _absolute(uri, folder))
    else:
        for joint in root.iter("joint"):
            effort = _positive_float(joint.findtext("axis/limit/effort"))
            if effort is not None:
                model.effort_limits[joint.get("name")] = effort
        for link in root.iter("link"):
            for element in link.findall("collision"):
                link.remove(element)
                changed = True
        for uri_element in [*root.iter("uri")]:
            uri = (uri_element.text or "").strip()
            model.packages.add(_package_name(uri))
            uri_element.text = _absolute(uri, folder)
    model.packages.discard(None)
    if changed:
        model.text = ET.tostring(root, encoding="unicode")
    return model


def _register_packages(parser: Parser, path: Path, model: ModelFile, package_paths) -> None:
    """`package_paths` first, then, for each package the model names and the map lacks, the
    nearest ancestor folder of the model called so or whose package.xml declares that name."""
    package_map = parser.package_map()
    for name, folder in (package_paths or {}).items():
        folder = Path(folder)
        if not folder.is_dir():
            raise ArmModelError(f"{path}: package {name!r}: no folder {folder}")
        if package_map.Contains(name):
            package_map.Remove(name)
        package_map.Add(name, str(folder.resolve()))
    for name in sorted(model.packages):
        if package_map.Contains(name):
            continue
        for folder in path.resolve().parents:
            declared = None
            manifest = folder / "package.xml"
            if manifest.is_file():
                try:
                    declared = (ET.parse(manifest).getroot().findtext("name") or "").strip()
                except ET.ParseError:
                    declared = None
            if folder.name == name or declared == name:
                package_map.Add(name, str(folder))
                break


def parse(plant: MultibodyPlant, path: Path, model: ModelFile, package_paths) -> ModelInstanceIndex:
    """Add the model to `plant` (one model instance), as `prepare` rewrote it."""
    parser = Parser(plant)
    _register_packages(parser, path, model, package_paths)
    try:
        if model.text is None:
            instances = parser.AddModels(str(path))
        else:
            instances = parser.AddModelsFromString(model.text, model.file_type)
    except RuntimeError as error:
        message = str(error).strip()
        first_line = message.splitlines()[0] if message else "parse error"
        # A rewritten model is parsed from a string: name the file it came from instead.
        first_line = first_line.replace(f"<literal-string>.{model.file_type}", f"{path.name} (without collisions)")
        raise ArmModelError(f"{path}: {first_line}") from None
    if len(instances) != 1:
        raise ArmModelError(f"{path}: expected one model, found {len(instances)}")
    return instances[0]
