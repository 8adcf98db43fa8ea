"""Push the arm yourself: a scenario simulated live in Meshcat, at real-time rate, with sliders in
the page's control panel ("Open Controls") for the push's azimuth, elevation (deg) and magnitude
(N; the arrow keys up and down step it), a switch for the kernel law (1: the scenario's law runs,
0: the arm holds still) and two read-outs, the tool's position (mm) and orientation (mrad)
deviation from the theoretical pose, as they happen. The push acts where the scenario's first push
does (its point in the last link). Prints the page's address, then one status line a second.

Runs until Ctrl-C (exit 130) or --duration seconds of simulated time (exit 0); a push the arm
cannot take (a joint out of its range, a blow-up: the scenario's `stop` rules) ends it with one
line, exit 3. --set PATH=VALUE overrides a field of the scenario, as for `kernel-drake run`.
"""

import argparse
import sys

from kernel_drake.apps.cli import EXIT_RUN_FAILED, ArgumentParser, add_set_argument, positive_seconds, run_guarded
from kernel_drake.apps.launch import lazy
from kernel_drake.data import scenario_file
from kernel_drake.sim.scenario import load_scenario

live_sim = lazy("kernel_drake.sim.live")
recording = lazy("kernel_drake.viz.recording")

MIN_RATE, MAX_RATE = 0.1, 1000.0  # as the scenario's simulator.target_realtime_rate


def realtime_rate(text: str) -> float:
    """An argparse type: a real-time rate from `MIN_RATE` to `MAX_RATE`."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text[:40]!r}") from None
    if not MIN_RATE <= value <= MAX_RATE:
        raise argparse.ArgumentTypeError(f"must be from {MIN_RATE:g} to {MAX_RATE:g}, got {text[:40]!r}")
    return value


def run(*, scenario_path, overrides=(), duration_s=None, realtime_rate: float = 1.0, meshcat=None, report=print):
    """Load the scenario, open the page (a new Meshcat unless `meshcat`), print its address and run
    live until `duration_s` (None: Ctrl-C); returns the last deviation."""
    scenario = load_scenario(scenario_file(scenario_path), overrides=overrides)
    live_sim.check_live(scenario)
    meshcat = meshcat or recording.quiet_meshcat()
    live = live_sim.build_live(scenario, meshcat, realtime_rate=realtime_rate)
    report(f"live: {scenario.name} at {meshcat.web_url()} (open it; the sliders are under Open Controls; Ctrl-C stops)")
    return live_sim.run_live(live, duration_s=duration_s, report=report)


def main(argv=None, prog: str = "live") -> int:
    """The `kernel-drake live` command: parse `argv`, run, return the exit code."""
    parser = ArgumentParser(prog=prog, description=__doc__)
    parser.add_argument("scenario", help="scenario YAML file, or the name of a shipped scenario (kernel-drake list)")
    add_set_argument(parser)
    parser.add_argument("--duration", type=positive_seconds, metavar="S",
                        help="stop after S seconds of simulated time (default: run until Ctrl-C)")  # fmt: skip
    parser.add_argument("--rate", type=realtime_rate, default=1.0, metavar="R",
                        help="target real-time rate (default 1: as fast as the arm would move)")  # fmt: skip
    args = parser.parse_args(argv)

    def body() -> int:
        load_scenario(scenario_file(args.scenario), overrides=args.set)  # a bad input: said before pydrake loads
        try:
            run(scenario_path=args.scenario, overrides=args.set, duration_s=args.duration, realtime_rate=args.rate)
        except live_sim.LiveRunStopped as stopped:
            print(f"{prog}: {args.scenario}: {stopped}", file=sys.stderr)
            return EXIT_RUN_FAILED
        return 0

    return run_guarded(prog, body)


if __name__ == "__main__":
    sys.exit(main())
