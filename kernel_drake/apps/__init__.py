"""The `kernel-drake` command (also `python -m kernel_drake`): one subcommand per application,
each a module of this package. `kernel-drake CMD --help` says more."""

import sys

from kernel_drake import __version__
from kernel_drake.apps.launch import launch

# subcommand -> (module of kernel_drake.apps, what it does)
COMMANDS = {
    "run": ("run_scenario", "simulate one scenario (a file or a shipped name): logs, summary, figures, recording"),
    "record": ("record", "simulate a scenario and write a standalone 3-D recording (HTML)"),
    "reproduce": (
        "reproduce_paper",
        "reproduce the paper's section 5: figures, numbers beside the paper's, recordings",
    ),
    "compare": ("compare_methods", "the paper's method, online anchors and the conventional methods under pushes"),
    "online": ("online_stability", "do online anchors make the redundant joints oscillate?"),
    "singular": ("singular_push", "a kernel trajectory into a singular configuration under a push, plotted"),
    "kernel": ("show_kernel", "A, L, the fibrations and the kernel direction of an arm at a configuration"),
    "calibrate": ("calibrate_rate", "recompute the one calibrated number, the q7 rate"),
    "choose-start": ("choose_start", "reproduce the choice of the paper arm's start configuration"),
    "choose-start-arm8": ("choose_start_arm8", "reproduce the choice of the 8-joint arm's start configuration"),
    "start-sensitivity": ("start_sensitivity", "how much the paper's predicted numbers depend on the start"),
    "study": ("run_study", "a sweep of scenarios (a study file) on Dask: results.csv, point files, plots"),
    "compare-hardware": ("compare_methods_hardware", "the methods ranked ideal and on realistic hardware"),
    "predict-hardware": ("predict_hardware", "the paper's push deviations predicted on realistic hardware (cached)"),
    "drill": ("drill", "drilling through bone-like layers with the tool's axis held: deviations, breakthrough, plunge"),
    "contact": ("contact", "contact tasks on Drake's contact physics: press, pushed, layers, breakthrough, slide"),
    "force-envelope": ("force_envelope", "which pushes can the arm hold? static and simulated force envelopes"),
    "best-posture": ("best_posture", "where to stand for a known force: the best posture on the start's self-motion"),
    "force-aware": ("force_aware_push", "holding still, the linear and the force-aware kernel law under a large push"),
    "list": ("catalogue", "what is shipped: scenarios, studies, arms and methods, one line each"),
    "show": ("show_scenario", "a scenario fully resolved (defaults, --set), as YAML that runs the same"),
    "validate": ("validate_file", "check a scenario or study file, model included, without running it"),
    "plot": ("plot_run", "draw a finished run's or reproduction's figures again from its saved logs"),
    "live": ("live", "push the arm yourself: a scenario live in Meshcat with sliders for the push and the kernel law"),
}


def _usage() -> str:
    width = max(map(len, COMMANDS))
    lines = [f"  {name:{width}}  {what}" for name, (_, what) in COMMANDS.items()]
    return (
        "usage: kernel-drake COMMAND [ARGS ...]   (kernel-drake COMMAND --help; kernel-drake --version)\n\ncommands:\n"
        + "\n".join(lines)
    )


def main(argv=None) -> int:
    """Dispatch `kernel-drake COMMAND ARGS` to the command's module."""
    argv = sys.argv[1:] if argv is None else list(argv)
    if not argv or argv[0] in ("-h", "--help"):
        print(__doc__.split("\n\n")[0].replace("\n", " ") + "\n\n" + _usage())
        return 0 if argv else 2
    if argv[0] == "--version":
        print(f"kernel-drake {__version__}")
        return 0
    command, *rest = argv
    if command not in COMMANDS:
        print(f"kernel-drake: unknown command {command[:40]!r}; one of {', '.join(COMMANDS)}", file=sys.stderr)
        return 2
    return launch(COMMANDS[command][0], rest, prog=f"kernel-drake {command}")
