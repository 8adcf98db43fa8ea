"""Do the methods rank the same on realistic hardware? (`scripts/compare_methods_hardware.py`)

The methods of `kernel_drake.methods` that the question is about — the paper's (planned anchors
every 1 s), ours (projected anchors with measured-pose feedback) and the pseudo-inverse baseline
closed on the measured pose — under the paper's three pushes, each run ideal and with `draws`
seeded draws of `hardware: {profile: realistic}` (models/README.md), on the study engine. Per
method and push: the max measured orientation error (rad; as in `kernel_drake.methods`) ideal, and
realistic median and 5–95 % band; per push, the methods ranked by it, ideal and realistic (median).
"""

from pathlib import Path

import numpy as np
import yaml

from kernel_drake import methods
from kernel_drake.report import markdown_table
from kernel_drake.study import loads_study, run_study

CHOSEN = (methods.PAPER_METHOD, methods.BEST_METHOD, methods.BASELINE_METHOD)
PUSHES = ("frontal", "below", "left")
METRIC = "measured.orientation_error_rad.max"


def _base(method: str, push: str, duration_s: float, directory: Path) -> Path:
    """The scenario file of `method` under `push` (the text `methods.scenario_for` loads)."""
    text = methods.METHODS[method].yaml + f"\nname: {method}.{push}\nduration_s: {duration_s}\n"
    text += methods.PUSH_YAML % push + "\n"
    path = directory / "scenarios" / f"{method}.{push}.yaml"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


def _values(base: Path, name: str, seeds: list[int], realistic: bool, out_dir: Path, client, log) -> np.ndarray:
    tree = {"name": name, "base": base.name, "mode": "zip", "metrics": [METRIC],
            "set": ["hardware.profile=realistic"] if realistic else [],
            "axes": [{"field": "hardware.seed" if realistic else "random_seed", "values": seeds}]
            + ([{"field": "random_seed", "values": seeds}] if realistic else [])}  # fmt: skip
    study = loads_study(yaml.safe_dump(tree), source=f"<{name}>", directory=base.parent)
    table = run_study(study, out_dir=out_dir / "studies" / name, client=client, plots=False, log=log)
    return table.loc[table["status"] == "ok", METRIC].to_numpy(float)


def compare(*, draws: int, duration_s: float, out_dir, client, log=print) -> dict:
    """{"rows": per method and push, "ranking": per push ideal and realistic, "survives": bool}."""
    out_dir = Path(out_dir)
    rows = []
    for method in CHOSEN:
        for push in PUSHES:
            base = _base(method, push, duration_s, out_dir)
            ideal = _values(base, f"{method}.{push}.ideal", [0], False, out_dir, client, log)
            real = _values(base, f"{method}.{push}.realistic", list(range(draws)), True, out_dir, client, log)
            p05, med, p95 = np.percentile(real, [5, 50, 95]) if len(real) else (np.nan,) * 3
            rows.append({"method": method, "push": push, "ideal_rad": float(ideal[0]) if len(ideal) else None,
                         "realistic_median_rad": float(med), "realistic_p05_rad": float(p05),
                         "realistic_p95_rad": float(p95), "realistic_draws_ok": len(real)})  # fmt: skip
    ranking = {}
    for push in PUSHES:
        here = [r for r in rows if r["push"] == push]
        ranking[push] = {
            "ideal": [r["method"] for r in sorted(here, key=lambda r: r["ideal_rad"])],
            "realistic": [r["method"] for r in sorted(here, key=lambda r: r["realistic_median_rad"])],
        }
    survives = all(r["ideal"] == r["realistic"] for r in ranking.values())
    return {"draws": draws, "duration_s": duration_s, "rows": rows, "ranking": ranking, "survives": survives}


def markdown(result: dict) -> str:
    table = markdown_table(
        ("method", "push", "ideal [rad]", "realistic median [5–95 %] [rad]"),
        [(r["method"], r["push"], f"{r['ideal_rad']:.2e}",
          f"{r['realistic_median_rad']:.2e} [{r['realistic_p05_rad']:.2e}–{r['realistic_p95_rad']:.2e}]")
         for r in result["rows"]],
    )  # fmt: skip
    ranks = markdown_table(
        ("push", "ideal ranking (best first)", "realistic ranking (median)"),
        [(p, " < ".join(r["ideal"]), " < ".join(r["realistic"])) for p, r in result["ranking"].items()],
    )
    verdict = "survives" if result["survives"] else "does not survive"
    return (f"# The methods on realistic hardware\n\nMax measured orientation error, {result['draws']} draws of "
            f"`hardware: {{profile: realistic}}` per method and push.\n\n{table}\n\n{ranks}\n\n"
            f"The ideal ranking {verdict} on realistic hardware.\n")  # fmt: skip
