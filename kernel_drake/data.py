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


def scenario_file(name_or_path) -> Path:
    """A scenario file: the path if it exists, else the shipped scenario of that name."""
    path = Path(name_or_path)
    if path.exists() or path.suffix in (".yaml", ".yml") or len(path.parts) > 1:
        return path
    shipped = DIAGRAMS_DIR / f"{path.name}.yaml"
    if shipped.is_file():
        return shipped
    names = shipped_scenarios()  # the closest few: the whole list outgrows one line
    closest = difflib.get_close_matches(path.name, names, n=4, cutoff=0.0)
    raise ScenarioError(f"{name_or_path}: no such file, nor a shipped scenario ({len(names)} in diagrams/; "
                        f"closest: {', '.join(closest)})")  # fmt: skip
