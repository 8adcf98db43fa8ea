"""The models and scenarios shipped with the package (importlib.resources: a checkout, an
editable install and an installed wheel alike), and finding a scenario by name."""

import difflib
from importlib import resources
from pathlib import Path

from kernel_drake.config import ScenarioError

MODELS_DIR = Path(str(resources.files("kernel_drake.models")))  # models/ of the source tree
DIAGRAMS_DIR = Path(str(resources.files("kernel_drake.diagrams")))  # diagrams/ of the source tree


def shipped_scenarios() -> list[str]:
    """The names of the shipped scenarios (diagrams/<name>.yaml)."""
    return sorted(p.stem for p in DIAGRAMS_DIR.glob("*.yaml"))


def scenario_places(name_or_path, *, directory=None) -> list[Path]:
    """Where the scenario `name_or_path` may be, in the order tried: the path itself (relative to
    `directory` if given, else to the working folder), then, for a bare name with or without
    `.yaml`, the shipped diagrams/<name>.yaml."""
    path = Path(name_or_path)
    places = [path if directory is None else Path(directory) / path]
    if len(path.parts) == 1 and path.suffix != ".yml":
        places.append(DIAGRAMS_DIR / (path.name if path.suffix == ".yaml" else f"{path.name}.yaml"))
    return places


def exists(path) -> bool:
    """Whether `path` exists (False for a name the system refuses, one too long)."""
    try:
        return Path(path).exists()
    except OSError:
        return False


def not_found(places, names, *, source: str, error=ScenarioError, kind: str = ""):
    """The one-line error (`error`) for a file found in none of `places` (in the order tried; the
    last one shipped): the places and the closest few of the shipped `names` (`kind`: what they
    are) to the last place's name; the whole list outgrows one line."""
    tried = ", ".join(str(Path(place).absolute()) for place in places)
    closest = difflib.get_close_matches(Path(places[-1]).stem, names, n=4, cutoff=0.0)
    shipped = f"shipped {kind}" if kind else "shipped"
    return error(f"file not found (tried {tried}; closest of the {len(names)} {shipped}: {', '.join(closest)})",
                 source=source)  # fmt: skip


def scenario_file(name_or_path, *, directory=None) -> Path:
    """A scenario file: the first of `scenario_places` that exists; else a one-line ScenarioError
    naming the places tried (and the closest shipped names)."""
    places = scenario_places(name_or_path, directory=directory)
    for place in places:
        if exists(place):
            return place
    if len(places) == 1:
        tried = places[0].absolute()
        raise ScenarioError(f"file not found (tried {tried})", source=str(name_or_path))
    raise not_found(places, shipped_scenarios(), source=str(name_or_path))
