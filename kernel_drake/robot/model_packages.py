"""Model files named by their package, not by where a package manager put them: `package://NAME/PATH`.

A scenario (`arm.model`) or `load_arm`/`add_arm` (`model_path`) may name the model
``package://example-robot-data/robots/panda_description/urdf/panda.urdf`` instead of a
site-packages path. The package NAME is found, first match wins:

1. `package_paths` ({NAME: folder}), as for the model's meshes;
2. an ament resource index (the ROS 2 layout, which cmeel wheels such as `example-robot-data`
   install): `<prefix>/share/ament_index/resource_index/packages/NAME` gives `<prefix>/share/NAME`,
   for each prefix of `AMENT_PREFIX_PATH` and the `cmeel.prefix` of each `sys.path` folder;
3. the installed Python distribution called NAME: the folder called NAME holding its package.xml.

A package that none of these find is refused in one line; for the packages our shipped scenarios
name (`EXTRAS`), that line names the `pip install 'kernel_drake[EXTRA]'` that provides it.

The model is PATH in that folder (PATH may not leave it with `..`), and NAME → folder is added to
the package map, so that the model's own `package://NAME/…` meshes resolve the same way.
"""

from __future__ import annotations

import importlib.metadata
import os
import re
import sys
from pathlib import Path, PurePosixPath

from kernel_drake.robot.model_file import ArmModelError

SCHEME = "package://"
MODEL_SUFFIXES = (".urdf", ".sdf", ".xml")
# A package URI as given, or as a path: Path() folds "//" to "/", and a scenario loader that
# joins a relative `arm.model` to its folder gives "<folder>/package:/NAME/PATH".
_URI = re.compile(r"(?:^|.*/)package:/+([^/]+)/(.+)$")
# The extra of kernel_drake (pyproject.toml) that installs each package the shipped scenarios name.
EXTRAS = {"example-robot-data": "arms"}


def package_uri(model_path) -> str | None:
    """`package://NAME/PATH` if `model_path` names one (also as a Path, or joined to a scenario's
    folder), else None (a plain file path)."""
    text = str(model_path)
    if not text.startswith("package:") and ("/package:/" not in text or Path(text).exists()):
        return None
    match = _URI.match(text)
    return f"{SCHEME}{match.group(1)}/{match.group(2)}" if match else text


def _indexed(name: str, search_path) -> Path | None:
    """The package's folder from an ament resource index (AMENT_PREFIX_PATH, cmeel prefixes)."""
    prefixes = [Path(p) for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    prefixes += [Path(p) / "cmeel.prefix" for p in search_path if p]
    for prefix in prefixes:
        if (prefix / "share" / "ament_index" / "resource_index" / "packages" / name).is_file():
            folder = prefix / "share" / name
            if folder.is_dir():
                return folder
    return None


def _distribution(name: str, search_path) -> Path | None:
    """The folder called `name` with a package.xml in the Python distribution called `name`."""
    try:
        found = next(iter(importlib.metadata.distributions(name=name, path=list(search_path))), None)
    except ValueError:
        return None
    for file in (found.files or []) if found is not None else []:
        if file.name == "package.xml" and file.parent.name == name:
            return Path(file.locate()).parent
    return None


def missing_package(name: str) -> str:
    """The one-line reason that package `name` was not found, naming how to install it."""
    if name in EXTRAS:
        return f"package {name!r} is not installed (pip install 'kernel_drake[{EXTRAS[name]}]')"
    return (
        f"{SCHEME}{name}: unknown package {name!r} (install the Python package that provides it, "
        f"e.g. pip install {name}, or give package_paths={{{name!r}: folder}})"
    )


def package_folder(name: str, package_paths=None, search_path=None) -> Path:
    """The folder of package `name` (see the module docstring), looked for in the folders
    `search_path` (default: sys.path); ArmModelError if none."""
    if package_paths and name in package_paths:
        folder = Path(package_paths[name])
        if not folder.is_dir():
            raise ArmModelError(f"{SCHEME}{name}: package {name!r}: no folder {folder}")
        return folder
    search_path = sys.path if search_path is None else search_path
    folder = _indexed(name, search_path) or _distribution(name, search_path)
    if folder is None:
        raise ArmModelError(missing_package(name))
    return folder


def resolve_model(model_path, package_paths, default: Path) -> tuple[Path, dict | None]:
    """The model file of `model_path` (None: `default`; a file path; or a `package://` URI) and
    the package paths to parse it with (`package_paths`, plus the model's own package)."""
    uri = None if model_path is None else package_uri(model_path)
    if uri is not None:
        name, _, rest = uri[len(SCHEME) :].partition("/")
        if not name or not rest or ".." in PurePosixPath(rest).parts:
            raise ArmModelError(f"{uri}: expected package://NAME/PATH, PATH inside the package")
        folder = package_folder(name, package_paths)
        path, package_paths = folder / rest, {**(package_paths or {}), name: folder}
        if not path.exists():
            raise ArmModelError(f"{uri}: model file not found in package {name!r} ({folder})")
    else:
        path = default if model_path is None else Path(model_path)
    if not path.exists():  # a FIFO, device or directory: refused by name when it is read
        raise ArmModelError(f"{path}: model file not found")
    if path.suffix.lower() not in MODEL_SUFFIXES:
        raise ArmModelError(f"{path}: expected a URDF (.urdf) or SDFormat (.sdf) file")
    return path, package_paths
