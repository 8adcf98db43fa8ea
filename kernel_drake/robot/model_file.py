"""Reading an arm's model file (URDF or SDFormat) for Drake's parser, third-party ones included.

* *Bounded, read once, checked.* The model must be a regular file (a FIFO, device or directory
  is refused before it is opened) of at most `MAX_MODEL_BYTES`, UTF-8 XML without a DTD (no
  entity is ever expanded); it is read once and Drake parses those bytes, never the file again.
  `kernel_drake.robot.model_checks` checks the XML first (numbers, inertias, the kinematic tree), so
  Drake never sees a NaN, a non-physical inertia it would silently replace, or a closed chain.
* *Collision geometry is not loaded.* The simulation has no contact, and Drake cannot use
  `.stl`/`.dae` meshes for collision once a SceneGraph is attached. Every `<collision>` element
  is dropped from the XML before parsing, as are the ROS-only `<safety_controller>` and
  `<calibration>` tags (Drake ignores them with a warning), and every relative mesh path is made
  absolute against the model file's folder so that visuals still resolve. A file that needs
  none of this is given to Drake as it is (so its line numbers are the file's).
* *`package://NAME/…` URIs* resolve through Drake's package map, extended by `package_paths`
  ({NAME: folder}) and by the model's own ancestor folders: one called NAME, or one whose
  `package.xml` declares NAME (the ROS layout: the model lives inside its package).
* *Visual meshes* (once the package map is known): each one that exists, and each file it names
  (an OBJ's material libraries and their textures, a glTF's buffers and images), is a regular
  file of at most `MAX_MESH_BYTES`; together at most `MAX_MESHES_TOTAL_BYTES`.
* The joints' effort limits are read from the file (`<limit effort>`, SDFormat
  `<axis><limit><effort>`), for actuators `kernel_drake.robot.arm` may have to add.
* `drake_log_held`: Drake's log records while a model loads are held back, dropped if loading
  fails (the one-line error says what is wrong) and passed on if it succeeds.
"""

from __future__ import annotations

import contextlib
import io
import json
import logging
import math
import os
import re
import stat
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path
from urllib.parse import unquote

from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import ModelInstanceIndex

from kernel_drake.config import InputError, excerpt
from kernel_drake.robot.model_checks import DRAKE, MOMENTS, ModelProblem, check_model, owner_name

MAX_MODEL_BYTES = 20_000_000  # a model file (20 MB)
MAX_MESH_BYTES = 50_000_000  # one visual mesh, or one file it names (.mtl, texture, buffer)
MAX_MESHES_TOTAL_BYTES = 200_000_000  # all of a model's mesh files together
MAX_MESH_FILES = 10_000  # mesh files and the files they name, of one model
MAX_MANIFEST_BYTES = 1_000_000  # a package.xml searched for a package's name


class ArmModelError(InputError):
    """The model file cannot be used as a serial revolute arm (message names file and reason)."""


ET.register_namespace("drake", DRAKE[1:-1])  # keep `drake:` tags as Drake's parser reads them
# Tags of URDF joints that only ROS uses; Drake warns that it ignores them.
_ROS_ONLY_JOINT_TAGS = ("safety_controller", "calibration")


@dataclass
class ModelFile:
    """What `prepare` learned from the model file."""

    file_type: str  # "urdf" or "sdf"
    text: str = ""  # the XML for Drake's parser: the file's own, or rewritten
    rewritten: bool = False  # collisions or ROS-only tags dropped, or mesh paths made absolute
    effort_limits: dict = field(default_factory=dict)  # joint name -> effort limit (N·m), > 0 only
    packages: set = field(default_factory=set)  # package names that package:// URIs refer to
    meshes: list = field(default_factory=list)  # (owner, field, URI) of each visual mesh
    warnings: list = field(default_factory=list)  # one line each, said once the arm is loaded


def _drop_inertia(link: ET.Element, file_type: str) -> str:
    """Zero the rotational inertia of a massless link welded to the world (Drake would otherwise
    replace it with its own, with a warning); the one-line warning that says so."""
    inertia = link.find("inertial/inertia")
    if inertia is None:  # SDFormat: unit moments by default
        inertia = ET.SubElement(link.find("inertial"), "inertia")
    for moment in MOMENTS:
        if file_type == "urdf":
            inertia.set(moment, "0")
        elif inertia.find(moment) is not None:
            inertia.find(moment).text = "0"
    if file_type == "sdf":  # SDFormat's missing diagonal moments default to 1
        for moment in ("ixx", "iyy", "izz"):
            if inertia.find(moment) is None:
                ET.SubElement(inertia, moment).text = "0"
    return f"{owner_name(link)}: mass 0 with a non-zero inertia, welded to the world: its inertia is ignored"


# -- bounded files ------------------------------------------------------------------------------


def check_file_size(path: Path, limit: int) -> int | None:
    """The size of the regular file at `path`, None if there is none (the caller's to report);
    ModelProblem if it is a FIFO, device or directory, or over `limit` bytes (by stat, unopened)."""
    try:
        info = os.stat(path)
    except OSError:
        return None
    if not stat.S_ISREG(info.st_mode):
        raise ModelProblem("not a regular file (a FIFO, device or directory)")
    if info.st_size > limit:
        raise ModelProblem(f"{info.st_size} bytes, over the limit of {limit} bytes")
    return info.st_size


def read_bounded(path: Path, limit: int) -> bytes:
    """The bytes of a regular file of at most `limit` bytes, read once: refused before it is
    opened when it is no regular file or too large, and checked again once open."""
    if check_file_size(path, limit) is None:
        raise ModelProblem("cannot read it (no such file, or no permission)")
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))  # a FIFO swapped in: no wait
    except OSError as error:
        raise ModelProblem(f"cannot read it: {error.strerror}") from None
    with os.fdopen(fd, "rb") as file:
        if not stat.S_ISREG(os.fstat(file.fileno()).st_mode):
            raise ModelProblem("not a regular file (a FIFO, device or directory)")
        data = file.read(limit + 1)
    if len(data) > limit:
        raise ModelProblem(f"more than {limit} bytes, over the limit")
    return data


def parse_xml(data: bytes) -> tuple[ET.Element, str]:
    """The XML tree of `data` and its text. Refused: text that is not UTF-8 (all Drake's parser
    reads) or declares another encoding; a DTD (a `<!DOCTYPE`/`<!ENTITY` declaration: entities
    are never expanded, no "billion laughs"); XML that is not well-formed; and namespace
    declarations that Drake's parser, which ignores namespaces, would read differently from us:
    a default namespace, or the `drake:` prefix bound to another URI."""
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as error:
        raise ModelProblem(f"XML: not UTF-8 text (byte {error.start})") from None
    declared = re.match(r"\ufeff?\s*<\?xml[^>]*?encoding\s*=\s*[\"']([^\"']*)", text)
    if declared and declared.group(1).lower() not in ("utf-8", "utf8", "us-ascii", "ascii"):
        raise ModelProblem(f"XML: encoding {excerpt(declared.group(1))}: only UTF-8 is accepted")
    if re.search(r"<!\s*(DOCTYPE|ENTITY)", text, re.IGNORECASE):
        raise ModelProblem("XML: a <!DOCTYPE> or <!ENTITY> declaration is not accepted (entities are not expanded)")
    root = None
    try:
        for event, item in ET.iterparse(io.BytesIO(data), events=("start", "start-ns")):
            if event == "start-ns":
                _check_namespace(*item)
            elif root is None:
                root = item
    except ET.ParseError as error:
        # Drake's parser (tinyxml2) calls this XML_ERROR; it never sees XML we cannot check.
        raise ModelProblem(f"XML_ERROR: not well-formed XML: {error}") from None
    return root, text


def _check_namespace(prefix: str, uri: str) -> None:
    if prefix == "" and uri:
        raise ModelProblem(f"XML: a default namespace ({excerpt(uri)}) is not accepted")
    if (prefix == "drake") != (uri == DRAKE[1:-1]):
        raise ModelProblem(f"XML: namespace prefix {prefix!r} bound to {excerpt(uri)}: use xmlns:drake={DRAKE[1:-1]!r}")


# -- the model's XML ----------------------------------------------------------------------------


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


def _drop(parent: ET.Element, tags) -> bool:
    """Remove `parent`'s children with these tags; whether there were any."""
    found = [element for tag in tags for element in parent.findall(tag)]
    for element in found:
        parent.remove(element)
    return bool(found)


def _rewrite_urdf(robot: ET.Element, folder: Path, model: ModelFile) -> bool:
    changed = False
    for joint in robot.iter("joint"):
        limit = joint.find("limit")
        effort = _positive_float(limit.get("effort")) if limit is not None else None
        if effort is not None:
            model.effort_limits[joint.get("name")] = effort
        changed |= _drop(joint, _ROS_ONLY_JOINT_TAGS)
    for link in robot.iter("link"):
        changed |= _drop(link, ("collision",))
        for mesh in link.findall("visual/geometry/mesh"):
            uri = mesh.get("filename", "")
            model.packages.add(_package_name(uri))
            model.meshes.append((owner_name(link), "visual/geometry/mesh", _absolute(uri, folder)))
    for mesh in robot.iter("mesh"):
        uri = mesh.get("filename", "")
        changed |= _absolute(uri, folder) != uri
        mesh.set("filename", _absolute(uri, folder))
    return changed


def _rewrite_sdf(root: ET.Element, folder: Path, model: ModelFile) -> bool:
    changed = False
    for joint in root.iter("joint"):
        effort = _positive_float(joint.findtext("axis/limit/effort"))
        if effort is not None:
            model.effort_limits[joint.get("name")] = effort
    for link in root.iter("link"):
        changed |= _drop(link, ("collision",))
        for uri_element in link.findall("visual/geometry/mesh/uri"):
            uri = (uri_element.text or "").strip()
            model.meshes.append((owner_name(link), "visual/geometry/mesh/uri", _absolute(uri, folder)))
    for uri_element in root.iter("uri"):
        uri = (uri_element.text or "").strip()
        model.packages.add(_package_name(uri))
        changed |= _absolute(uri, folder) != uri_element.text
        uri_element.text = _absolute(uri, folder)
    return changed


def prepare(path: Path) -> ModelFile:
    """Read the model file (bounded, once), check its XML, and note its effort limits, package
    names and visual meshes; its text for Drake is rewritten (without collision geometry and
    ROS-only joint tags, relative mesh paths made absolute) if it needs that."""
    try:
        root, text = parse_xml(read_bounded(path, MAX_MODEL_BYTES))
        file_type = {"robot": "urdf", "sdf": "sdf"}.get(root.tag)
        if file_type is None:
            raise ModelProblem(f"root element {excerpt(root.tag)}: must be <robot> (URDF) or <sdf> (SDFormat)")
        model = ModelFile(file_type)
        model.rewritten = (_rewrite_urdf if file_type == "urdf" else _rewrite_sdf)(root, path.parent, model)
        for link in check_model(root, file_type):
            model.warnings.append(_drop_inertia(link, file_type))
            model.rewritten = True
    except ModelProblem as problem:
        raise ArmModelError(f"{path}: {problem}") from None
    model.packages.discard(None)
    model.text = ET.tostring(root, encoding="unicode") if model.rewritten else text
    return model


# -- packages and meshes ------------------------------------------------------------------------


def _declared_package(manifest: Path) -> str | None:
    """The name a package.xml declares (None if it cannot be read: it is only a hint)."""
    try:
        root, _ = parse_xml(read_bounded(manifest, MAX_MANIFEST_BYTES))
    except ModelProblem:
        return None
    return (root.findtext("name") or "").strip()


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
            manifest = folder / "package.xml"
            if folder.name == name or (manifest.is_file() and _declared_package(manifest) == name):
                package_map.Add(name, str(folder))
                break


def _local_file(uri: str, package_map) -> Path | None:
    """The local file a mesh URI names, None where Drake resolves it (or reports it) alone."""
    if uri.startswith("file://"):
        return Path(uri[len("file://") :])
    name = _package_name(uri)
    # drake_models is remote: resolving it downloads it (Drake's parser does that itself).
    if name is None or name == "drake_models" or not package_map.Contains(name):
        return None
    return Path(package_map.GetPath(name)) / uri[len(f"package://{name}/") :]


# The files a mesh names, which a viewer (Meshcat: record.py) reads too: an OBJ's material
# libraries, a material library's texture maps (the last word of the line).
_NAMED = {
    ".obj": re.compile(rb"^[ \t]*mtllib[ \t]+(.+?)[ \t]*$", re.M),
    ".mtl": re.compile(rb"^[ \t]*(?:map_\w+|bump|disp|decal|refl)[ \t]+(?:.*[ \t])?(\S+)[ \t]*$", re.M),
}


def _named_files(file: Path) -> list[Path]:
    """The files an OBJ, material library or glTF mesh names (a glTF: its buffers and images)."""
    suffix = file.suffix.lower()
    if suffix not in (*_NAMED, ".gltf"):
        return []
    data = read_bounded(file, MAX_MESH_BYTES)
    if suffix != ".gltf":
        found = [match.group(1).decode("utf-8", "replace") for match in _NAMED[suffix].finditer(data)]
        return [file.parent / name for line in found for name in (line.split() if suffix == ".obj" else [line])]
    try:
        document = json.loads(data)
    except ValueError:
        return []  # not readable: Drake's to report
    items = [i for key in ("buffers", "images") for i in document.get(key) or []] if isinstance(document, dict) else []
    uris = [unquote(i["uri"]) for i in items if isinstance(i, dict) and isinstance(i.get("uri"), str)]
    return [file.parent / uri for uri in uris if not uri.startswith("data:")]


def _check_meshes(path: Path, model: ModelFile, package_map) -> None:
    """Each visual mesh that exists, and each file it names, is a regular file of at most
    MAX_MESH_BYTES; all together at most MAX_MESHES_TOTAL_BYTES in MAX_MESH_FILES files. A
    missing one is Drake's to report (`load_arm`, without a SceneGraph, never reads visuals)."""
    total, counted = 0, set()
    for owner, where, uri in model.meshes:
        file = _local_file(uri, package_map)
        pending = [] if file is None else [file]
        while pending:
            file = pending.pop()
            key = os.path.realpath(file)
            try:
                size = None if key in counted else check_file_size(file, MAX_MESH_BYTES)
                if size is None:
                    continue
                counted.add(key)
                total += size
                if total > MAX_MESHES_TOTAL_BYTES or len(counted) > MAX_MESH_FILES:
                    raise ModelProblem(
                        f"the model's mesh files exceed {MAX_MESHES_TOTAL_BYTES} bytes or {MAX_MESH_FILES} files"
                    )
                pending.extend(_named_files(file))
            except ModelProblem as problem:
                raise ArmModelError(f"{path}: {owner}: {where}: {file}: {problem}") from None


_STRING_SOURCE = re.compile(r"<literal-string>\.(?:urdf|sdf)|<data-string>")


def named_source(text: str, path: Path, model: ModelFile) -> str:
    """Drake's message about the model, which it parsed from a string, naming the file instead."""
    return _STRING_SOURCE.sub(f"{path.name} (rewritten)" if model.rewritten else path.name, text)


def parse(plant: MultibodyPlant, path: Path, model: ModelFile, package_paths) -> ModelInstanceIndex:
    """Add the model to `plant` (one model instance), from the text `prepare` checked."""
    parser = Parser(plant)
    _register_packages(parser, path, model, package_paths)
    _check_meshes(path, model, parser.package_map())
    try:
        instances = parser.AddModelsFromString(model.text, model.file_type)
    except (RuntimeError, ValueError, SystemExit) as error:
        # Drake's parser raises RuntimeError; a few of its checks end as ValueError or SystemExit.
        message = str(error).strip()
        first_line = message.splitlines()[0] if message else "parse error"
        raise ArmModelError(f"{path}: {named_source(first_line, path, model)}") from None
    if len(instances) != 1:
        raise ArmModelError(f"{path}: expected one model, found {len(instances)}")
    return instances[0]


# -- Drake's log --------------------------------------------------------------------------------

# Drake's parser warning that it ignores a tag (or an attribute) of the model: the tag's name.
_IGNORED_TAGS = (
    re.compile(r"contains a (\w+) element .* not currently support"),
    re.compile(r"'(\w+)' attribute of a joint/dynamics tag\. MultibodyPlant does not currently support"),
    re.compile(r"The (?:tag|attribute) '([\w:]+)' found .* currently unsupported and will be ignored"),
    re.compile(r"specifies a (mimic) element that will be ignored"),
)
_PARSER_WARNING = re.compile(r"^(?P<source>.*?):\d+: warning: (?P<text>.*)$", re.S)


class _Held(logging.Handler):
    def __init__(self):
        super().__init__()
        self.records = []
        self.rename = None  # text -> text, applied to the messages passed on
        self.model = None  # (file name, "URDF" or "SDF"): the summary of ignored tags names them

    def emit(self, record: logging.LogRecord) -> None:
        self.records.append(record)


def _ignored_tag(record: logging.LogRecord) -> str | None:
    """The tag that a parser warning says Drake ignores, or None (any other record)."""
    found = _PARSER_WARNING.match(record.getMessage()) if record.levelno == logging.WARNING else None
    for pattern in _IGNORED_TAGS if found else ():
        tag = pattern.search(found.group("text"))
        if tag:
            return tag.group(1)
    return None


def summarised(records: list, model: tuple[str, str]) -> list:
    """`records` with Drake's warnings that it ignores a tag of `model` (file name, type) made one
    warning where the first was: "arm.urdf: Drake ignored 14 URDF tags it does not support
    (friction ×7, mechanicalReduction ×7)"; the ignored ones themselves go down to DEBUG.
    Errors and every other warning are kept as they are."""
    counts, kept, first = {}, [], None
    for record in records:
        tag = _ignored_tag(record)
        if tag is None:
            kept.append(record)
            continue
        counts[tag] = counts.get(tag, 0) + 1
        record.levelno, record.levelname = logging.DEBUG, "DEBUG"
        kept.append(record)
        first = len(kept) - 1 if first is None else first
    if first is not None:
        total, name = sum(counts.values()), model[0]
        tags = ", ".join(f"{tag} ×{n}" for tag, n in counts.items())
        line = f"{name}: Drake ignored {total} {model[1]} tag{'s' if total > 1 else ''} it does not support ({tags})"
        summary = logging.makeLogRecord({**vars(kept[first]), "msg": line, "args": None})
        summary.levelno, summary.levelname = logging.WARNING, "WARNING"
        kept.insert(first, summary)
    return kept


@contextlib.contextmanager
def drake_log_held():
    """Within the block, records of Drake's logger ("drake") reach neither its handlers nor the
    root's: they are held, dropped if the block raises (its one-line error says what is wrong)
    and passed on, in order, once the logger is restored if it succeeds (renamed by the held
    handler's `rename`, which the block may set: Drake names a model parsed from a string so;
    and, if the block sets the held handler's `model`, Drake's warnings that it ignores tags
    of it as one line, see `summarised`)."""
    logger, held = logging.getLogger("drake"), _Held()
    handlers, propagate = list(logger.handlers), logger.propagate
    for handler in handlers:
        logger.removeHandler(handler)
    logger.addHandler(held)
    logger.propagate = False
    try:
        yield held
    finally:
        logger.removeHandler(held)
        for handler in handlers:
            logger.addHandler(handler)
        logger.propagate = propagate
    for record in held.records:
        if held.rename is not None:
            record.msg, record.args = held.rename(record.getMessage()), None
    records = held.records if held.model is None else summarised(held.records, held.model)
    for record in records:
        if logger.isEnabledFor(record.levelno):
            logger.handle(record)
