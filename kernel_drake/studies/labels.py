"""Labels a person would write for a study's metrics and axis fields (`label`, `title_text`), and
the scale a metric is drawn at (`metric_scale`: radians of deviation as mrad, ...).

`METRICS` and `FIELDS` name the paths the shipped studies use; any other path is labelled from its
parts: the unit suffix (`_rad`, `_s`, `_N`, `_m`, `_mm`, `_Nm`, `_rad_per_s`) becomes the unit in
parentheses, an index (`pushes[0]`) is dropped from a one-push path, underscores become spaces,
e.g. `pushes[0].rise_s` → "push rise (s)"."""

from __future__ import annotations

import re

# path: (words, unit drawn, scale from the stored value to the drawn unit)
METRICS = {
    "deviation.orientation_rad.max": ("max deviation, measured vs theoretical", "mrad", 1e3),
    "deviation.orientation_rad.final": ("final deviation, measured vs theoretical", "mrad", 1e3),
    "measured.orientation_error_rad.max": ("max measured orientation error", "mrad", 1e3),
    "measured.orientation_error_rad.final": ("final measured orientation error", "mrad", 1e3),
    "theoretical.orientation_error_rad.max": ("max theoretical orientation error", "mrad", 1e3),
    "theoretical.orientation_error_rad.final": ("final theoretical orientation error", "mrad", 1e3),
    "measured.position_error_mm.max_norm": ("max measured position error", "mm", 1.0),
    "theoretical.position_error_mm.max_norm": ("max theoretical position error", "mm", 1.0),
    "tracking_error_rad.rms": ("RMS tracking error q − q_d", "mrad", 1e3),
    "torque_Nm.saturated": ("a torque saturated", "", 1.0),
    "push.peak_N": ("push peak", "N", 1.0),
    "sensor.peak_force_N": ("sensor's peak force", "N", 1.0),
    "kernel.min_singular_value": ("smallest singular value of [L; A]", "", 1.0),
    "kernel.anchors": ("kernel trajectories (anchors)", "", 1.0),
    "kernel.held_from_s": ("held still from", "s", 1.0),
}
FIELDS = {
    "pushes[0].peak_N": ("push peak", "N"),
    "pushes[0].vector": ("push direction", ""),
    "pushes[0].direction": ("push direction", ""),
    "pushes[0].start_s": ("push start", "s"),
    "kernel.anchor": ("re-anchoring source", ""),
    "kernel.period_s": ("re-anchoring period", "s"),
    "kernel.law": ("kernel law", ""),
    "servo.damping_ratio": ("servo damping ratio", ""),
    "servo.bandwidth_rad_per_s": ("servo bandwidth", "rad/s"),
    "arm.q0_rad": ("start configuration q0", "rad"),
    "duration_s": ("duration", "s"),
}
UNITS = (("_rad_per_s", "rad/s"), ("_Nm", "N·m"), ("_mm", "mm"), ("_rad", "rad"), ("_N", "N"), ("_m", "m"),
         ("_s", "s"))  # fmt: skip
PLURALS = {"pushes": "push", "contacts": "contact"}


def _parts(path: str) -> tuple[str, str]:
    """(words, unit) of a path not in the tables."""
    unit = ""
    words = []
    for part in path.split("."):
        part = re.sub(r"\[0\]$", "", part)
        part = PLURALS.get(part, part)
        for suffix, name in UNITS:
            if part.endswith(suffix) and part != suffix[1:]:
                part, unit = part[: -len(suffix)], name
                break
        words.append(part.replace("_", " "))
    return " ".join(w for w in words if w), unit


def words_and_unit(path: str) -> tuple[str, str]:
    """(words, unit) a person would write for a metric or field path (unit "" when none)."""
    if path in METRICS:
        return METRICS[path][:2]
    if path in FIELDS:
        return FIELDS[path]
    return _parts(path)


def metric_scale(path: str) -> float:
    """The factor from a metric's stored value to the unit its label names (1 if not in METRICS)."""
    return METRICS[path][2] if path in METRICS else 1.0


def label(path: str) -> str:
    """An axis label: "max deviation, measured vs theoretical (mrad)", "push peak (N)"."""
    words, unit = words_and_unit(path)
    return f"{words} ({unit})" if unit else words


def title_text(metric: str, field: str) -> str:
    """A title: "max deviation, measured vs theoretical against push peak"."""
    return f"{words_and_unit(metric)[0]} against {words_and_unit(field)[0]}"
