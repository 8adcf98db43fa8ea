"""contact.md's methods side by side (`kernel_drake.experiments.contact_methods`): rows grouped by
task across the method suffixes and the hardware, and the verdicts from the numbers."""

from kernel_drake.experiments.contact_methods import FIGURES, comparison_lines, task_of


def row(scenario, method, hardware="ideal", **figures):
    values = dict.fromkeys((key for key, _, _ in FIGURES), None)
    return {"scenario": scenario, "method": method, "hardware": hardware, **values, **figures}


def test_rows_are_grouped_by_task_and_hardware():
    assert task_of(row("contact_press_impedance", "impedance")) == "contact_press (ideal)"
    assert task_of(row("contact_press_parallel_realistic", "parallel", "realistic")) == "contact_press (realistic)"
    assert (
        task_of(row("contact_press_pushed_force_aware", "kernel/force_aware/explicit"))
        == "contact_press_pushed (ideal)"
    )


def test_the_verdicts_say_where_the_kernel_method_beats_and_loses():
    rows = [
        row("contact_press", "kernel/linear/explicit", ss_error_pct=0.5, min_torque_margin=0.4, lunge_mm=0.05),
        row("contact_press_impedance", "impedance", ss_error_pct=0.1, min_torque_margin=0.3, lunge_mm=0.5),
        row("contact_slide", "kernel/linear/explicit", ss_error_pct=0.2),  # one method only: no table
    ]
    text = "\n".join(comparison_lines(rows))
    assert "### contact_press (ideal)" in text and "contact_slide" not in text
    assert "* steady-state force error (%): kernel 0.5 loses to impedance 0.1" in text
    assert "* smallest torque margin: kernel 0.4 beats impedance 0.3" in text, "a higher margin is better"
    assert "* lunge past the breakthrough (mm): kernel 0.05 beats impedance 0.5" in text
    assert "overshoot" not in text.split("|---|")[-1], "no verdict on a figure neither has"


def test_no_section_without_two_methods_on_a_task():
    assert comparison_lines([row("contact_press", "kernel/linear/explicit", ss_error_pct=0.1)]) == []
