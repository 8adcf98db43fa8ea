"""Print a scenario fully resolved — every field with its default filled in, the --set overrides
applied, a relative model path made absolute — as YAML that Drake's loader reads back
(`pydrake.common.yaml.yaml_dump_typed`): `kernel-drake show paper_frontal_push --set
pushes[0].peak_N=20 > mine.yaml` gives a file `kernel-drake run mine.yaml` runs the same.

Bad input prints one line naming the file, the field and the reason, and exits 2."""

import sys

from pydrake.common.yaml import yaml_dump_typed

from kernel_drake.apps.cli import ArgumentParser, add_set_argument, run_guarded
from kernel_drake.data import scenario_file
from kernel_drake.sim.scenario import Scenario, load_scenario


def resolved_yaml(scenario: Scenario) -> str:
    """`scenario` as YAML of every field (Drake's typed dump), loadable by `loads_scenario`."""
    return yaml_dump_typed(scenario)


def main(argv=None, prog: str = "show_scenario") -> int:
    """The `kernel-drake show` command: parse `argv`, print the resolved scenario, return the exit code."""
    parser = ArgumentParser(prog=prog, description=__doc__)
    parser.add_argument("scenario", help="scenario YAML file, or the name of a shipped scenario")
    add_set_argument(parser, dest="overrides")
    args = parser.parse_args(argv)

    def body() -> int:
        print(resolved_yaml(load_scenario(scenario_file(args.scenario), overrides=args.overrides)), end="")
        return 0

    return run_guarded(prog, body)


if __name__ == "__main__":
    sys.exit(main())
