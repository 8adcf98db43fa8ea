"""What the realistic hardware profile predicts for the paper's three push experiments.

`predict(...)` runs, on the study engine (`kernel_drake.studies.spec`, Dask), for each of
`PUSH_EXPERIMENTS`:

* ``draws``: the scenario with ``hardware: {profile: realistic, seed: i}`` and ``random_seed: i``
  for i < `draws` → per paper number of that experiment (`kernel_drake.experiments.paper.PAPER_NUMBERS`, the
  same function of the run's summary as the ideal column): median, 5th and 95th percentiles;
* ``ablation``: each part of the profile alone (``hardware.only: [part]``), `ablation_draws` seeds;
* ``scaled``: each part alone at `SCALES` × its profile magnitude (``hardware.scale``), for "how
  large would it have to be".

The result is a JSON-able dict, cached in `CACHE` (diagrams/predictions/hardware_realistic.json,
shipped) by `kernel-drake predict-hardware` and read by `kernel-drake reproduce` (`attach`,
`markdown`); `profile_sha256` names the profile source the cache was computed with.
"""

import ast
import hashlib
import inspect

import numpy as np
import yaml

from kernel_drake import outputs as report
from kernel_drake.data import DIAGRAMS_DIR
from kernel_drake.experiments import paper
from kernel_drake.readback import ReadBackError, read_json
from kernel_drake.studies.runner import run_study
from kernel_drake.studies.spec import loads_study
from kernel_drake.studies.store import StudyStore
from kernel_drake.systems.hardware import profile as hardware_profile
from kernel_drake.systems.hardware.config import PARTS

PUSH_EXPERIMENTS = ("paper_frontal_push", "paper_push_below", "paper_push_left")
CACHE = DIAGRAMS_DIR / "predictions" / "hardware_realistic.json"
SCALES = (3.0, 10.0)
MAX_SHOWN_SCALE = 100.0  # an extrapolation beyond this says only that the part saturates


def profile_sha256() -> str:
    """The hash of the profile's code (its magnitudes and how it draws them; not its comments,
    docstrings or imports): a cache of another profile is stale."""
    tree = ast.parse(inspect.getsource(hardware_profile))
    for node in ast.walk(tree):
        body = getattr(node, "body", None)
        if isinstance(body, list):
            node.body = [s for s in body if not _docstring_or_import(s)] or [ast.Pass()]
    return hashlib.sha256(ast.dump(tree).encode()).hexdigest()[:16]


def _docstring_or_import(statement) -> bool:
    docstring = isinstance(statement, ast.Expr) and isinstance(getattr(statement, "value", None), ast.Constant)
    return docstring or isinstance(statement, (ast.Import, ast.ImportFrom))


def _study(name: str, experiment: str, axes: dict):
    tree = {"name": name, "base": f"{experiment}.yaml", "mode": "zip", "set": ["hardware.profile=realistic"],
            "axes": [{"field": field, "values": values} for field, values in axes.items()],
            "metrics": ["deviation.orientation_rad.max"]}  # fmt: skip
    return loads_study(yaml.safe_dump(tree), source=f"<{name}>", directory=DIAGRAMS_DIR)


def _numbers(experiment: str) -> list:
    return [n for n in paper.PAPER_NUMBERS if n.experiment == experiment]


def _values(table, experiment: str) -> tuple[np.ndarray, dict]:
    """(one row per ok point, one column per paper number of `experiment`; the status counts)."""
    store = StudyStore(table.attrs["out_dir"])
    rows = []
    for key in table.loc[table["status"] == "ok", "key"]:
        summary = store.read(key)[0]["summary"]
        rows.append([n.ours(summary) for n in _numbers(experiment)])
    counts = table["status"].value_counts().to_dict()
    return np.array(rows, float).reshape(-1, len(_numbers(experiment))), {k: int(v) for k, v in counts.items()}


def _seeds(count: int, repeat: int = 1) -> dict:
    seeds = list(range(count)) * repeat
    return {"hardware.seed": seeds, "random_seed": seeds}


def _run(study, out_dir, client, log):
    return run_study(study, out_dir=out_dir / study.name, client=client, plots=False, log=log)


def predict_experiment(experiment: str, *, draws: int, ablation_draws: int, out_dir, client, log=print) -> dict:
    """The draws, the ablation and the scaled ablation of one experiment (module docstring)."""
    numbers = _numbers(experiment)
    values, counts = _values(_run(_study(f"hw_{experiment}", experiment, _seeds(draws)), out_dir, client, log),
                             experiment)  # fmt: skip
    p05, med, p95 = np.percentile(values, [5, 50, 95], axis=0) if len(values) else np.full((3, len(numbers)), np.nan)
    rows = [{"experiment": experiment, "quantity": n.quantity, "unit": n.unit, "paper": n.paper,
             "median": float(med[i]), "p05": float(p05[i]), "p95": float(p95[i]),
             "paper_inside_band": bool(p05[i] <= n.paper <= p95[i])} for i, n in enumerate(numbers)]  # fmt: skip
    result = {"rows": rows, "draws_ok": len(values), "statuses": counts, "ablation": {}, "scaled": {}}
    for label, scale in (("ablation", 1.0), *((f"scaled_{s:g}", s) for s in SCALES)):
        axes = {"hardware.only": [[p] for p in PARTS for _ in range(ablation_draws)],
                **_seeds(ablation_draws, len(PARTS))}  # fmt: skip
        if scale != 1.0:
            axes["hardware.scale"] = [scale] * len(axes["hardware.only"])
        table = _run(_study(f"hw_{experiment}_{label}", experiment, axes), out_dir, client, log)
        store = StudyStore(table.attrs["out_dir"])
        per_part = {}
        for part in PARTS:
            keys = table.loc[(table["status"] == "ok") & (table["hardware.only"].astype(str).str.contains(part)), "key"]
            summaries = [store.read(k)[0]["summary"] for k in keys]
            per_part[part] = [float(np.median([n.ours(s) for s in summaries])) if summaries else None
                              for n in numbers]  # fmt: skip
        if scale == 1.0:
            result["ablation"] = per_part
        else:
            result["scaled"][f"{scale:g}"] = per_part
    return result


def predict(*, draws: int = 50, ablation_draws: int = 10, out_dir, client, log=print) -> dict:
    """The prediction for every push experiment (module docstring); a JSON-able dict."""
    experiments = {e: predict_experiment(e, draws=draws, ablation_draws=ablation_draws, out_dir=out_dir,
                                         client=client, log=log) for e in PUSH_EXPERIMENTS}  # fmt: skip
    return {"profile": "realistic", "profile_sha256": profile_sha256(), "draws": draws,
            "ablation_draws": ablation_draws, "scales": list(SCALES), "parts": list(PARTS),
            "experiments": experiments}  # fmt: skip


def load_cache(path=CACHE) -> dict | None:
    """The cached prediction, or None if there is none or it is not what `predict` writes (read
    bounded: `kernel_drake.readback`)."""
    try:
        return read_json(path, _check_prediction)
    except ReadBackError:
        return None


ROW_KEYS = {"experiment", "quantity", "median", "p05", "p95", "paper_inside_band"}


def _check_prediction(value) -> None:
    if not isinstance(value, dict) or not isinstance(value.get("experiments"), dict) or "draws" not in value:
        raise TypeError("not a prediction (a mapping with draws and the mapping experiments)")
    for experiment in value["experiments"].values():
        rows = experiment.get("rows") if isinstance(experiment, dict) else None
        if not isinstance(rows, list) or not all(isinstance(r, dict) and set(r) >= ROW_KEYS for r in rows):
            raise TypeError("an experiment's rows are not rows of the prediction")


def _by_row(prediction: dict) -> dict:
    return {(r["experiment"], r["quantity"]): r for e in prediction["experiments"].values() for r in e["rows"]}


def attach(rows: list[dict], prediction: dict | None) -> list[dict]:
    """The comparison rows with realistic_median, realistic_p05, realistic_p95, paper_inside_band
    (for the rows the prediction covers; the others unchanged)."""
    if prediction is None:
        return rows
    found = _by_row(prediction)
    for row in rows:
        r = found.get((row["experiment"], row["quantity"]))
        if r is not None:
            row.update(realistic_median=r["median"], realistic_p05=r["p05"], realistic_p95=r["p95"],
                       paper_inside_band=r["paper_inside_band"])  # fmt: skip
    return rows


def markdown(rows: list[dict], prediction: dict | None) -> str:
    """The summary's section on the realistic-hardware prediction (or why there is none)."""
    if prediction is None:
        return ("## Realistic hardware\n\nNo prediction cached (diagrams/predictions/hardware_realistic.json): "
                "the table has no realistic-hardware column; `kernel-drake predict-hardware` computes it.")  # fmt: skip
    stale = "" if prediction.get("profile_sha256") == profile_sha256() else (
        "\n\n**Stale**: the cache was computed with another version of kernel_drake/hardware_profile.py.")  # fmt: skip
    lines = [f"* **{r['experiment']}, {r['quantity']}**: paper {r['paper_text']} {r['unit']}, realistic "
             f"{paper.realistic_band(r)} the 5–95 % band" for r in rows if "realistic_median" in r]  # fmt: skip
    head = (f"## Realistic hardware\n\nThe column \"{paper.REALISTIC_COLUMN}\": {prediction['draws']} seeded draws of "
            "`hardware: {profile: realistic}` per push experiment (models/README.md gives each magnitude and its "
            "source; they were fixed before this comparison), cached by `kernel-drake predict-hardware` in "
            "diagrams/predictions/hardware_realistic.json.")  # fmt: skip
    return "\n".join([head + stale, "", *lines, "", ablation_table(prediction), "", required_table(prediction)])


def required_scale(values: list, paper_value: float) -> tuple[float | None, bool]:
    """(the scale of a part's magnitude at which its median reaches `paper_value`, extrapolated?):
    log-log interpolation over the scales (1, *SCALES) of `values`; beyond the last, extrapolated
    from the last two; None if the medians do not grow toward it."""
    scales = np.log([1.0, *SCALES])
    if any(v is None or v <= 0 for v in values):
        return None, False
    logs = np.log(values)
    target = np.log(paper_value)
    for i in range(len(scales) - 1):
        lo, hi = logs[i], logs[i + 1]
        if min(lo, hi) <= target <= max(lo, hi) and hi != lo:
            return float(np.exp(scales[i] + (target - lo) * (scales[i + 1] - scales[i]) / (hi - lo))), False
    slope = (logs[-1] - logs[-2]) / (scales[-1] - scales[-2])
    if target < logs[0] or slope <= 0.05:
        return None, False
    return float(np.exp(scales[-1] + (target - logs[-1]) / slope)), True


def required_table(prediction: dict) -> str:
    """Per paper number outside its band: how many times its profile magnitude each part alone needs."""
    body = []
    for experiment, e in prediction["experiments"].items():
        for i, r in enumerate(e["rows"]):
            if r["paper_inside_band"]:
                continue
            cells = []
            for part in prediction["parts"]:
                values = [e["ablation"][part][i], *(e["scaled"][f"{s:g}"][part][i] for s in prediction["scales"])]
                scale, extrapolated = required_scale(values, r["paper"])
                if scale is not None and extrapolated and scale > MAX_SHOWN_SCALE:
                    cells.append(f"> {MAX_SHOWN_SCALE:g}× (saturates)")
                else:
                    cells.append("–" if scale is None else f"{'≈' if extrapolated else ''}{scale:.3g}×")
            body.append((experiment, r["quantity"], f"{r['paper']:g}", *cells))
    return ("How large each imperfection alone would have to be (× its profile magnitude) for its median to "
            "reach the paper's value (log-log interpolation over 1×, 3×, 10×; ≈: extrapolated beyond 10×; "
            "–: it does not grow toward it; a jump between 3× and 10× is a loss of stability, not a growth):\n\n"
            + report.markdown_table(("experiment", "quantity", "paper", *prediction["parts"]), body))  # fmt: skip


def ablation_table(prediction: dict) -> str:
    """Per paper number: the paper's value and the median with each part alone, at 1× and at each scale."""
    headers = ["experiment", "quantity", "paper", "all parts", *[f"{p} ×{s:g}" for p in prediction["parts"]
                                                                  for s in (1.0, *prediction["scales"])]]  # fmt: skip
    body = []
    for experiment, e in prediction["experiments"].items():
        for i, r in enumerate(e["rows"]):
            cells = []
            for part in prediction["parts"]:
                cells.append(paper.format_value(e["ablation"][part][i], r["unit"]))
                cells += [paper.format_value(e["scaled"][f"{s:g}"][part][i], r["unit"]) for s in prediction["scales"]]
            body.append(
                (experiment, r["quantity"], f"{r['paper']:g}", paper.format_value(r["median"], r["unit"]), *cells)
            )
    return "One imperfection at a time (median of the seeds), at its profile magnitude and scaled:\n\n" + (
        report.markdown_table(headers, body))  # fmt: skip
