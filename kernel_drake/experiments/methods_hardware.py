"""Do the methods rank the same on realistic hardware? (`kernel-drake compare-hardware`)

The methods of `kernel_drake.experiments.methods` that the question is about — the paper's (planned anchors
every 1 s), ours (projected anchors with measured-pose feedback) and the pseudo-inverse baseline
closed on the measured pose — under the paper's three pushes, each run ideal and with `draws`
seeded draws of `hardware: {profile: realistic}` (models/README.md), on the study engine. Per
method and push: the max measured orientation error (rad; as in `kernel_drake.experiments.methods`) over the
whole run and over the push (from its start, `PUSH_START_S`: on realistic hardware the run's max
is the start transient, friction holding the joints as the kernel motion starts), ideal, and
realistic median and 5–95 % band; per push, the methods ranked by each, ideal and realistic (median).
"""

from pathlib import Path

import numpy as np
import yaml

from kernel_drake.experiments import methods
from kernel_drake.outputs import markdown_table, write_file
from kernel_drake.sim.scenario import ScenarioError, loads_scenario
from kernel_drake.studies.runner import run_study
from kernel_drake.studies.spec import loads_study
from kernel_drake.studies.store import StudyStore

CHOSEN = (methods.PAPER_METHOD, methods.BEST_METHOD, methods.BASELINE_METHOD)
PUSHES = ("frontal", "below", "left")
METRIC = "measured.orientation_error_rad.max"
PUSH_START_S = 0.5  # methods.PUSH_YAML's start
KINDS = ("run", "push")  # the max over the whole run, over the push


def _text(method: str, push: str, duration_s: float) -> str:
    """The scenario text of `method` under `push` (the text `methods.scenario_for` loads)."""
    text = methods.METHODS[method].yaml + f"\nname: {method}.{push}\nduration_s: {duration_s}\n"
    return text + methods.PUSH_YAML % push + "\n"


def check_inputs(duration_s: float) -> None:
    """Every scenario of the comparison, ideal and realistic, is valid and lasts into the push
    (ScenarioError, one line, if not): checked before anything is written or a cluster starts."""
    if not duration_s > PUSH_START_S:
        raise ScenarioError(f"--duration {duration_s:g}: the runs end before the push starts at {PUSH_START_S:g} s")
    for method in CHOSEN:
        for push in PUSHES:
            text = _text(method, push, duration_s)
            loads_scenario(text, source=f"<{method}.{push}>")
            loads_scenario(text, source=f"<{method}.{push}>", overrides=["hardware.profile=realistic"])


def _base(method: str, push: str, duration_s: float, directory: Path) -> Path:
    """The scenario file of `method` under `push`, written atomically, never through a link (`write_file`)."""
    text = _text(method, push, duration_s)
    return write_file(directory / "scenarios" / f"{method}.{push}.yaml", lambda p: p.write_text(text))


def _values(base: Path, name: str, seeds: list[int], realistic: bool, out_dir: Path, client, log) -> dict:
    """{kind: the max measured orientation error of every ok point} (KINDS)."""
    tree = {"name": name, "base": base.name, "mode": "zip", "metrics": [METRIC], "logs": True,
            "set": ["hardware.profile=realistic"] if realistic else [],
            "axes": [{"field": "hardware.seed" if realistic else "random_seed", "values": seeds}]
            + ([{"field": "random_seed", "values": seeds}] if realistic else [])}  # fmt: skip
    study = loads_study(yaml.safe_dump(tree), source=f"<{name}>", directory=base.parent)
    table = run_study(study, out_dir=out_dir / "studies" / name, client=client, plots=False, log=log)
    store, push = StudyStore(table.attrs["out_dir"]), []
    for key in table.loc[table["status"] == "ok", "key"]:
        logs = store.logs(key)
        error, t = logs["orientation_error_rad.measured"], logs["t_s"]
        push.append(float(error[t >= PUSH_START_S].max()))
    return {"run": table.loc[table["status"] == "ok", METRIC].to_numpy(float), "push": np.array(push)}


def _row(method: str, push: str, ideal: dict, real: dict) -> dict:
    row = {"method": method, "push": push, "realistic_draws_ok": len(real["run"])}
    for kind in KINDS:
        p05, med, p95 = np.percentile(real[kind], [5, 50, 95]) if len(real[kind]) else (np.nan,) * 3
        row.update({f"{kind}_ideal_rad": float(ideal[kind][0]) if len(ideal[kind]) else None,
                    f"{kind}_realistic_median_rad": float(med), f"{kind}_realistic_p05_rad": float(p05),
                    f"{kind}_realistic_p95_rad": float(p95)})  # fmt: skip
    return row


def compare(*, draws: int, duration_s: float, out_dir, client, log=print) -> dict:
    """{"rows": per method and push, "ranking": per push and kind ideal and realistic, "survives": per kind}."""
    out_dir = Path(out_dir)
    rows = []
    for method in CHOSEN:
        for push in PUSHES:
            base = _base(method, push, duration_s, out_dir)
            ideal = _values(base, f"{method}.{push}.ideal", [0], False, out_dir, client, log)
            real = _values(base, f"{method}.{push}.realistic", list(range(draws)), True, out_dir, client, log)
            rows.append(_row(method, push, ideal, real))
    ranking = {kind: {} for kind in KINDS}
    for kind in KINDS:
        for push in PUSHES:
            here = [r for r in rows if r["push"] == push]
            ranking[kind][push] = {
                "ideal": [r["method"] for r in sorted(here, key=lambda r: r[f"{kind}_ideal_rad"])],
                "realistic": [r["method"] for r in sorted(here, key=lambda r: r[f"{kind}_realistic_median_rad"])],
            }
    survives = {kind: all(r["ideal"] == r["realistic"] for r in ranking[kind].values()) for kind in KINDS}
    return {"draws": draws, "duration_s": duration_s, "push_start_s": PUSH_START_S, "rows": rows,
            "ranking": ranking, "survives": survives}  # fmt: skip


def markdown(result: dict) -> str:
    """The Markdown summary of the comparison on realistic hardware: the orientation errors (rad) per method and
    push, the rankings and whether the ideal ranking survives."""

    def cell(r, kind):
        return (f"{r[f'{kind}_realistic_median_rad']:.2e} [{r[f'{kind}_realistic_p05_rad']:.2e}–"
                f"{r[f'{kind}_realistic_p95_rad']:.2e}]")  # fmt: skip

    table = markdown_table(
        ("method", "push", "run: ideal", "run: realistic median [5–95 %]", "push: ideal",
         "push: realistic median [5–95 %]"),
        [(r["method"], r["push"], f"{r['run_ideal_rad']:.2e}", cell(r, "run"), f"{r['push_ideal_rad']:.2e}",
          cell(r, "push")) for r in result["rows"]],
    )  # fmt: skip
    parts = [f"# The methods on realistic hardware\n\nMax measured orientation error (rad) over the run and over "
             f"the push (t ≥ {result['push_start_s']:g} s), {result['draws']} draws of `hardware: {{profile: "
             f"realistic}}` per method and push.\n\n{table}"]  # fmt: skip
    for kind in KINDS:
        ranks = markdown_table(
            ("push", f"{kind}: ideal ranking (best first)", f"{kind}: realistic ranking (median)"),
            [(p, " < ".join(r["ideal"]), " < ".join(r["realistic"])) for p, r in result["ranking"][kind].items()],
        )
        verdict = "survives" if result["survives"][kind] else "does not survive"
        parts.append(f"{ranks}\n\nRanked by the max over the {kind}, the ideal ranking {verdict}.")
    return "\n\n".join(parts) + "\n"
