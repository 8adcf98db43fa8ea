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


def scenario_file(name_or_path, *, directory=None) -> Path:
    """A scenario file: the first of `scenario_places` that exists; else a one-line ScenarioError
    naming the places tried (and the closest shipped names)."""
    places = scenario_places(name_or_path, directory=directory)
    for place in places:
        try:
            if place.exists():
                return place
        except OSError:  # a name the system refuses (too long): not there
            pass
    tried = ", ".join(str(place.absolute()) for place in places)
    if len(places) == 1:
        raise ScenarioError(f"file not found (tried {tried})", source=str(name_or_path))
    names = shipped_scenarios()  # the closest few: the whole list outgrows one line
    closest = difflib.get_close_matches(places[1].stem, names, n=4, cutoff=0.0)
    raise ScenarioError(f"file not found (tried {tried}; closest of the {len(names)} shipped: "
                        f"{', '.join(closest)})", source=str(name_or_path))  # fmt: skip
