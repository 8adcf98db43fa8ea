"""Build a scenario's diagram (no simulation) and write its block diagram as Graphviz:
<name>.dot, and <name>.svg when the `dot` program is installed. The systems and ports carry
readable names, so the drawing reads like the paper's control scheme."""

import argparse
import shutil
import subprocess
from pathlib import Path

from kernel_drake.data import scenario_file
from kernel_drake.sim.builder import build_diagram
from kernel_drake.sim.scenario import load_scenario


def run(*, scenario, out: Path, max_depth: int = 1) -> Path:
    """Write out/<name>.dot (and .svg if Graphviz is there); returns the .dot file's path."""
    diagram, _ = build_diagram(scenario)
    names = [system.get_name() for system in diagram.GetSystems()]
    print(f"{scenario.name}: {len(names)} systems: {', '.join(names)}")
    out.mkdir(parents=True, exist_ok=True)
    dot = out / f"{scenario.name}.dot"
    dot.write_text(diagram.GetGraphvizString(max_depth=max_depth))
    print(f"wrote {dot}")
    if shutil.which("dot"):
        svg = dot.with_suffix(".svg")
        subprocess.run(["dot", "-Tsvg", str(dot), "-o", str(svg)], check=True)
        print(f"wrote {svg}")
    return dot


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("scenario", nargs="?", default="paper_frontal_push", help="a shipped name or a YAML file")
    parser.add_argument("--max-depth", type=int, default=1, help="how deep to draw the inner diagrams (the servo)")
    parser.add_argument("--out", type=Path, default=Path("out/examples"), help="output folder")
    args = parser.parse_args()
    run(scenario=load_scenario(scenario_file(args.scenario)), out=args.out, max_depth=args.max_depth)


if __name__ == "__main__":
    main()
