"""List what is shipped: the scenarios (`kernel-drake run NAME`), the studies (`kernel-drake study
NAME`), the arms (the model files) and the methods a scenario can choose (`kernel.method`,
`kernel.law`, `kernel.anchor`), one line each."""

import sys
import xml.etree.ElementTree as ET

import yaml

from kernel_drake.apps.cli import ArgumentParser, add_json_argument, json_text, run_guarded
from kernel_drake.data import DIAGRAMS_DIR, MODELS_DIR, shipped_scenarios
from kernel_drake.systems.kernel_config import ANCHOR_SOURCES
from kernel_drake.systems.kernel_config import LAWS as KERNEL_LAWS

METHODS = {
    "kernel.method: kernel": "the paper's kernel trajectories, re-anchored every kernel.period_s",
    "kernel.method: pseudoinverse": "the conventional method: J⁺ task-space feedback plus the null-space projection of the rates",
}
LAWS = {
    "linear": "the paper's law: constant rates of the independent joints",
    "force_aware": "the self-motion climbs the torque margin for the sensed force",
    "planned": "the self-motion follows a planned path to the posture that holds the sensed force best",
}
ANCHORS = {
    "planned": "re-anchor on the planned configuration (the paper's)",
    "measured": "re-anchor on the measured configuration",
    "projected": "re-anchor on the part of the measured deflection that lies in the kernel",
}


_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)  # libyaml's, where PyYAML has it: 10x faster


def _description(path) -> str:
    """The `description:` of a YAML file, or ""."""
    try:
        tree = yaml.load(path.read_text(), Loader=_LOADER)
    except (OSError, yaml.YAMLError):
        return ""
    return str(tree.get("description", "")) if isinstance(tree, dict) else ""


def _joints(path) -> str:
    """'N joints' of a URDF (its revolute and continuous joints), or ''."""
    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError):
        return ""
    return f"{sum(j.get('type') in ('revolute', 'continuous') for j in root.iter('joint'))} joints"


def sections() -> dict[str, list[tuple[str, str]]]:
    """{section: [(name, one line)]} of everything shipped."""
    studies = sorted((DIAGRAMS_DIR / "studies").glob("*.yaml"))
    return {
        "scenarios": [(name, _description(DIAGRAMS_DIR / f"{name}.yaml")) for name in shipped_scenarios()],
        "studies": [(p.stem, _description(p)) for p in studies],
        "arms": [(p.name, _joints(p)) for p in sorted(MODELS_DIR.glob("*.urdf"))],
        "methods": [
            *METHODS.items(),
            *((f"kernel.law: {law}", LAWS.get(law, "")) for law in KERNEL_LAWS),
            *((f"kernel.anchor: {a}", ANCHORS.get(a, "")) for a in ANCHOR_SOURCES),
        ],
    }


def text(only: str | None = None) -> str:
    """The listing as text, one section or all."""
    blocks = []
    for section, rows in sections().items():
        if only and section != only:
            continue
        width = max((len(name) for name, _ in rows), default=0)
        blocks.append("\n".join([f"{section}:", *(f"  {name:{width}}  {line}".rstrip() for name, line in rows)]))
    return "\n\n".join(blocks)


def main(argv=None, prog: str = "catalogue") -> int:
    """The `kernel-drake list` command: parse `argv`, print the listing, return the exit code."""
    parser = ArgumentParser(prog=prog, description=__doc__)
    parser.add_argument("section", nargs="?", choices=("scenarios", "studies", "arms", "methods"),
                        help="only this section")  # fmt: skip
    add_json_argument(parser, what="{section: {name: line}}")
    args = parser.parse_args(argv)

    def body() -> int:
        if args.json:
            chosen = {s: dict(rows) for s, rows in sections().items() if s == (args.section or s)}
            print(json_text(chosen))
            return 0
        print(text(args.section))
        return 0

    return run_guarded(prog, body)


if __name__ == "__main__":
    sys.exit(main())
