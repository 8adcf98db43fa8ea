"""Shared by the tests: file locations, subspace projectors, the kernel checks, running the
`kernel-drake` command, the third-party Panda, reading and screenshotting recordings."""

import base64
import contextlib
import importlib.metadata
import json
import os
import re
import resource
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import matplotlib.image
import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg

from kernel_drake.apps import COMMANDS
from kernel_drake.config import ScenarioError
from kernel_drake.kinematics.sensibility import kernel_svd
from kernel_drake.sim.builder import build_diagram
from kernel_drake.sim.scenario import loads_scenario

KERNEL_TOL = 1e-10
ROOT = Path(__file__).resolve().parent.parent  # the checkout: tests run from any directory
DIAGRAMS = ROOT / "diagrams"
SCRIPTS = ROOT / "scripts"  # the examples of the Python API


def projector(basis):
    """Orthogonal projector on the span of an orthonormal basis (columns)."""
    return basis @ basis.T


def assert_kernel_of_system_3(s, q):
    """Every SF_0 column is in Ker A ∩ Ker L (≤ 1e-10) and the eigenvector route (AᵀA, LᵀL)
    spans the same subspace as the SVD of the stacked Jacobian."""
    for k in s.sf0.T:
        assert np.linalg.norm(s.A @ k) <= KERNEL_TOL, f"|A k| at q = {q}"
        assert np.linalg.norm(s.L @ k) <= KERNEL_TOL, f"|L k| at q = {q}"
    by_svd = kernel_svd(s.jacobian)
    assert by_svd.shape == s.sf0.shape
    assert np.linalg.norm(projector(by_svd) - projector(s.sf0)) <= 1e-8, f"routes differ at q = {q}"


MEMORY_BUDGET_BYTES = 2 * 1024**3


@contextlib.contextmanager
def memory_budget(extra_bytes: int = MEMORY_BUDGET_BYTES):
    """Within the block, this process may grow its address space by at most `extra_bytes`
    (RLIMIT_AS, soft limit; restored after): an input that makes us allocate more fails here with
    a MemoryError instead of swapping the machine."""
    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    with open("/proc/self/statm") as f:
        in_use = int(f.read().split()[0]) * resource.getpagesize()
    limit = in_use + extra_bytes if hard == resource.RLIM_INFINITY else min(hard, in_use + extra_bytes)
    resource.setrlimit(resource.RLIMIT_AS, (limit, hard))
    try:
        yield
    finally:
        resource.setrlimit(resource.RLIMIT_AS, (soft, hard))


@contextlib.contextmanager
def working_directory(path):
    """Run the block in `path` (contextlib.chdir is Python 3.11+)."""
    previous = os.getcwd()
    os.chdir(path)
    try:
        yield
    finally:
        os.chdir(previous)


SUBCOMMANDS = {module: command for command, (module, _) in COMMANDS.items()}  # app module -> subcommand


def app_command(name: str) -> list[str]:
    """The command line that runs the app module `kernel_drake.apps.<name>`:
    `python -m kernel_drake SUBCOMMAND` (its prog is "kernel-drake SUBCOMMAND")."""
    return [sys.executable, "-m", "kernel_drake", SUBCOMMANDS[name]]


def run_script(name: str, *args, timeout: float = 120, cwd=ROOT) -> subprocess.CompletedProcess:
    """The app `kernel_drake.apps.<name>` with ARGS through `python -m kernel_drake` in a
    subprocess (text output captured)."""
    command = [*app_command(name), *map(str, args)]
    return subprocess.run(command, cwd=cwd, capture_output=True, text=True, timeout=timeout)


def panda_urdf() -> Path | None:
    """The Franka Panda URDF of the example-robot-data wheel (a test extra), or None."""
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        return None
    path = Path(dist.locate_file("cmeel.prefix/share/example-robot-data/robots/panda_description/urdf/panda.urdf"))
    return path if path.is_file() else None


def recording_blobs(html: str) -> list[bytes]:
    """The Meshcat commands a standalone recording inlines (msgpack, base64 in the HTML)."""
    return [base64.b64decode(b) for b in re.findall(r"data:application/octet-binary;base64,([A-Za-z0-9+/=]+)", html)]


def chromium() -> str | None:
    return shutil.which("chromium") or shutil.which("chromium-browser") or shutil.which("google-chrome")


def screenshot(html: Path, png: Path, profile: Path, budget_ms: int = 1500) -> np.ndarray:
    """An 800×600 RGB screenshot of a page by headless Chromium (software GL)."""
    command = [
        chromium(), "--headless=new", "--no-sandbox", "--disable-gpu", "--enable-unsafe-swiftshader",
        "--use-angle=swiftshader", "--run-all-compositor-stages-before-draw", f"--virtual-time-budget={budget_ms}",
        "--disable-background-networking", "--disable-component-update", "--disable-sync", "--no-first-run",
        f"--user-data-dir={profile}", "--window-size=800,600", f"--screenshot={png}", html.as_uri(),
    ]  # fmt: skip
    subprocess.run(command, capture_output=True, timeout=90)
    assert png.exists(), f"chromium wrote no screenshot of {html.name}"
    return matplotlib.image.imread(png)[..., :3]


def text_boxes(fig) -> list:
    """(text, window extent) of every non-empty, visible text a drawn `fig` shows: the tick labels
    that are drawn, axis labels, offset texts, titles, legend texts and titles, annotations and the
    figure's own texts (`fig.canvas.draw()` first)."""
    canvas = FigureCanvasAgg(fig)  # a Figure made without pyplot has a base canvas
    canvas.draw()
    renderer = canvas.get_renderer()
    texts = [*fig.texts, fig._suptitle, fig._supxlabel, fig._supylabel, *(leg.texts for leg in fig.legends)]
    for ax in fig.axes:
        texts += [ax.title, ax._left_title, ax._right_title, *ax.texts]
        if ax.get_legend() is not None:
            texts += [*ax.get_legend().texts, ax.get_legend().get_title()]
        shown_axes = [a for a in ax._axis_map.values() if a.get_visible()] if ax.axison else []
        for axis in shown_axes:
            for tick in axis._update_ticks():  # the ticks the axis draws (inside its view)
                texts += [tick.label1, tick.label2]
            texts += [axis.label, axis.get_offset_text()]
    flat = []
    for t in texts:
        flat.extend(t if isinstance(t, list) else [t])
    shown = [t for t in flat if t is not None and t.get_visible() and t.get_text().strip()]
    return [(t.get_text(), t.get_window_extent(renderer)) for t in dict.fromkeys(shown)]


def overlapping_texts(fig, *, tolerance_px: float = 1.0) -> list:
    """The pairs of texts in `fig` whose boxes overlap by more than `tolerance_px` both ways."""
    boxes = text_boxes(fig)
    found = []
    for i, (a, box_a) in enumerate(boxes):
        for b, box_b in boxes[i + 1 :]:
            dx = min(box_a.x1, box_b.x1) - max(box_a.x0, box_b.x0)
            dy = min(box_a.y1, box_b.y1) - max(box_a.y0, box_b.y0)
            if dx > tolerance_px and dy > tolerance_px:
                found.append((a, b))
    return found


def kernel_field_error(kernel_yaml: str) -> str:
    """The one-line ScenarioError of a short scenario whose kernel section holds `kernel_yaml`
    (a `period_s` of 0.05 s added unless it sets one), raised by build_diagram; fails if none."""
    period = "" if "period_s" in kernel_yaml else "  period_s: 0.05\n"
    with pytest.raises(ScenarioError) as error:
        build_diagram(loads_scenario(f"duration_s: 0.1\nkernel:\n{period}  {kernel_yaml}\n", source="bad.yaml"))
    message = str(error.value)
    assert "\n" not in message and message.startswith("bad.yaml: "), message
    return message


@contextlib.contextmanager
def local_dask(tmp_path, workers: int, env=None):
    """A `dask scheduler` and `workers` `dask worker` processes on 127.0.0.1, each in a session of
    its own (a signal to its group reaches a worker's nanny and its worker process); yields (address,
    the processes: the scheduler first). Stopped at the end (SIGCONT for a stopped one, SIGTERM, then
    SIGKILL), the workers before the scheduler."""
    file, log = tmp_path / "scheduler.json", open(tmp_path / "dask.log", "w")  # noqa: SIM115
    processes = []

    def start(*args):
        processes.append(subprocess.Popen([sys.executable, "-m", "dask", *args], env=env, stdout=log, stderr=log,
                                          start_new_session=True))  # fmt: skip

    try:
        start("scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard", "--scheduler-file", str(file))
        deadline = time.monotonic() + 60
        while not file.is_file() and time.monotonic() < deadline:
            time.sleep(0.1)
        address = json.loads(file.read_text())["address"]
        assert address.startswith("tcp://127.0.0.1:"), address
        for _ in range(workers):
            start("worker", address, "--host", "127.0.0.1", "--nthreads", "1", "--no-dashboard")
        yield address, processes
    finally:
        for group in (processes[1:], processes[:1]):
            for process in group:
                os.killpg(process.pid, signal.SIGCONT)
                process.terminate()
            for process in group:
                try:
                    process.wait(timeout=20)
                except subprocess.TimeoutExpired:
                    os.killpg(process.pid, signal.SIGKILL)
                    process.wait(timeout=10)
        log.close()


@pytest.fixture
def dask_processes(tmp_path):
    """A `dask scheduler` and two `dask worker` processes on 127.0.0.1 (the scheduler retries a
    point whose worker dies once); its address."""
    env = {**os.environ, "DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES": "1"}
    with local_dask(tmp_path, 2, env) as (address, _):
        yield address
