"""`benchmarks.wall_parts`: the parts of a timed run for ours, watched and the floor (structure only, no timing)."""

from benchmarks import wall_parts


def test_the_parts_of_a_short_run_of_each_variant():
    out = wall_parts.measure("paper_three_kernels", reps=1, duration_s=0.05)
    for label in ("ours", "watched", "floor"):
        parts = out[label]
        assert all(parts[part] >= 0 for part in wall_parts.PARTS), (label, parts)
        assert parts["steps"] == 50, f"{label}: one RK2 step per servo period of 1 ms"
    assert out["watched"]["monitor_calls_per_sim_s"] == 1000.0, "the watchdog once per step"
    assert out["ours"]["python_calls_per_sim_s"]["force_sensor"] == 1000.0, "the sensor once per sample"
    assert "force_sensor" not in out["floor"]["python_calls_per_sim_s"], "the floor has its minimal sensor only"
