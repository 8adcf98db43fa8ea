"""`kernel-drake live` as a user runs it: the page's address, status lines, and Ctrl-C one line, exit 130."""

import signal
import subprocess

from helpers import ROOT, app_command


def test_ctrl_c_stops_the_live_run_with_one_line(tmp_path):
    """The run has no end of its own (no --duration): it prints the page and a status line a
    second, and SIGINT stops it, one line on stderr, exit 130."""
    command = [*app_command("live"), str(ROOT / "diagrams" / "paper_frontal_push.yaml"), "--rate", "1000"]
    process = subprocess.Popen(command, cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        first = process.stdout.readline()
        status = process.stdout.readline()
        process.send_signal(signal.SIGINT)
        _, stderr = process.communicate(timeout=120)
    finally:
        process.kill()
    assert first.startswith("live: paper_frontal_push at http://localhost:"), first
    assert status.startswith("t    1.00 s   push   0.0 N   deviation") and "kernel law on" in status, status
    lines = [line for line in stderr.splitlines() if not line.startswith("WARNING:drake")]
    assert process.returncode == 130, (process.returncode, stderr)
    assert len(lines) == 1 and "interrupted (Ctrl-C)" in lines[0], stderr
    assert not any(tmp_path.iterdir()), "a live run writes nothing"
