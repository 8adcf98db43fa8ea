"""Recordings show what their caption says: the start configuration as a translucent ghost, the
joint readout, the tool paths magnified (×100 by default) in their own colours, the push arrow in
magenta with its scale; Meshcat prints nothing; the Panda's recording stays within 5 MB; and a
headless Chromium screenshot shows the ghost and the magnified paths."""

import html as html_text
import logging
import os
import struct

import numpy as np
import pytest
from pydrake.geometry import Meshcat

from kernel_drake.experiments import paper
from kernel_drake.sim.builder import simulate
from kernel_drake.sim.scenario import load_scenario, loads_scenario
from kernel_drake.viz import recording, recording_scene

from helpers import chromium, panda_urdf, recording_blobs, screenshot

KINDS = ("theoretical", "measured")


# -- reading a recording: Meshcat's commands are msgpack, base64 in the HTML --------------------

_TYPED = {0x12: np.uint8, 0x15: np.int32, 0x16: np.uint32, 0x17: np.float32, 0x18: np.float64}


def unpack(data: bytes):
    """A minimal msgpack decoder (what Meshcat's commands use; typed arrays as numpy arrays)."""

    def read(i):
        b = data[i]
        if b <= 0x7F or b >= 0xE0:
            return (b if b <= 0x7F else b - 0x100), i + 1
        if 0x80 <= b <= 0x9F:
            return sequence(i + 1, b & 0x0F, b >= 0x90)
        if 0xA0 <= b <= 0xBF:
            return data[i + 1 : i + 1 + (b & 0x1F)].decode(), i + 1 + (b & 0x1F)
        if b in (0xC0, 0xC2, 0xC3):
            return {0xC0: None, 0xC2: False, 0xC3: True}[b], i + 1
        fixed = {0xCA: ">f", 0xCB: ">d", 0xCC: ">B", 0xCD: ">H", 0xCE: ">I", 0xCF: ">Q", 0xD0: ">b", 0xD1: ">h"}
        fixed.update({0xD2: ">i", 0xD3: ">q"})
        if b in fixed:
            size = struct.calcsize(fixed[b])
            return struct.unpack(fixed[b], data[i + 1 : i + 1 + size])[0], i + 1 + size
        sized = {0xC4: 1, 0xC5: 2, 0xC6: 4, 0xC7: 1, 0xC8: 2, 0xC9: 4, 0xD9: 1, 0xDA: 2, 0xDB: 4}
        if b in sized:
            w = sized[b]
            n = int.from_bytes(data[i + 1 : i + 1 + w], "big")
            j = i + 1 + w + (1 if 0xC7 <= b <= 0xC9 else 0)
            raw = data[j : j + n]
            if 0xC7 <= b <= 0xC9:
                kind = data[i + 1 + w]
                return (np.frombuffer(raw, _TYPED[kind]) if kind in _TYPED else raw), j + n
            return (raw.decode() if b >= 0xD9 else raw), j + n
        if 0xDC <= b <= 0xDF:
            w = 2 if b in (0xDC, 0xDE) else 4
            return sequence(i + 1 + w, int.from_bytes(data[i + 1 : i + 1 + w], "big"), b <= 0xDD)
        raise ValueError(f"msgpack byte {b:#x} at {i}")

    def sequence(i, n, is_array):
        items = []
        for _ in range(n if is_array else 2 * n):
            item, i = read(i)
            items.append(item)
        return (items if is_array else dict(zip(items[::2], items[1::2]))), i

    return read(0)[0]


def commands(html: str) -> list[dict]:
    return [unpack(blob) for blob in recording_blobs(html)]


def objects(html: str) -> dict:
    """{path: the three.js object JSON} of every set_object command."""
    return {c["path"]: c["object"] for c in commands(html) if c["type"] == "set_object"}


def animated_paths(html: str) -> set:
    [animation] = [c for c in commands(html) if c["type"] == "set_animation"]
    return {a["path"] for a in animation["animations"]}


def material(obj: dict) -> dict:
    return obj["materials"][0]


def color(rgba) -> int:
    """How Drake's Meshcat writes an Rgba as a three.js colour."""
    return (int(255 * rgba.r()) << 16) + (int(255 * rgba.g()) << 8) + int(255 * rgba.b())


def vertices(obj: dict) -> np.ndarray:
    return np.asarray(obj["geometries"][0]["data"]["attributes"]["position"]["array"], float).reshape(-1, 3)


# -- fixtures ---------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def short_run():
    scenario = load_scenario(paper.scenario_path("paper_push_left"))
    scenario.duration_s = 1.0
    return scenario, simulate(scenario)


@pytest.fixture(scope="module")
def recorded(short_run, tmp_path_factory):
    scenario, run = short_run
    path = recording.write_recording(tmp_path_factory.mktemp("rec") / "left.html", run, scenario)
    return path, path.read_text()


# -- the scene --------------------------------------------------------------------------------


def test_the_ghost_is_the_start_configuration_translucent_and_not_animated(recorded, short_run):
    _, html = recorded
    found = objects(html)
    ghost = {p: o for p, o in found.items() if p.startswith("/drake/ghost/")}
    arm = {p: o for p, o in found.items() if p.startswith("/drake/arm/")}
    assert len(ghost) == len(arm) >= 10, "one ghost object per arm visual"
    assert any("/link7/" in p for p in ghost)
    for obj in ghost.values():
        m = material(obj)
        assert m["color"] == color(recording_scene.GHOST_RGBA) and m["transparent"], m
        assert m["opacity"] == pytest.approx(recording_scene.GHOST_RGBA.a())
    animated = animated_paths(html)
    assert not any(p.startswith("/drake/ghost") for p in animated), "drawn once"
    assert "/drake/arm/link7" in animated


def test_the_joint_readout_has_a_bar_per_joint_animated(recorded, short_run):
    _, html = recorded
    _, run = short_run
    n = len(run.joint_names)
    found, animated = objects(html), animated_paths(html)
    for j in range(1, n + 1):
        assert f"/drake/joint_readout/q{j}/bar/box" in found
        assert f"/drake/joint_readout/q{j}/bar" in animated
    assert "/drake/joint_readout/zero" in found and "/drake/joint_readout/panel" in found


@pytest.mark.parametrize("options", [{}, {"path_scale": 20.0, "arrow_m_per_N": 0.01}])
def test_the_tool_paths_are_magnified_about_the_start_point(short_run, options, tmp_path):
    scenario, run = short_run
    html = recording.write_recording(tmp_path / "x.html", run, scenario, **options).read_text()
    scale = options.get("path_scale", 100.0)
    found = objects(html)
    for kind, rgba, r in zip(
        KINDS,
        (recording_scene.THEORETICAL_RGBA, recording_scene.MEASURED_RGBA),
        (1.7 * recording.PATH_RADIUS_M, recording.PATH_RADIUS_M),
    ):
        obj = found[f"/drake/path/{kind}"]
        assert material(obj)["color"] == color(rgba)
        V, p = vertices(obj), run.tool_position_m[kind]
        p_ref = run.tool_position_m["measured"][0]
        expected = scale * np.linalg.norm(p - p_ref, axis=1).max()
        assert expected > 5 * r, "an excursion longer than the tube is thick"
        assert np.linalg.norm(V - p_ref, axis=1).max() == pytest.approx(expected, abs=r + 1e-3)
        assert np.ptp(V, axis=0) == pytest.approx(scale * np.ptp(p, axis=0), abs=2 * r + 2e-3)
        assert np.linalg.norm(V - p_ref, axis=1).min() <= r + 1e-6, "the path starts at the start tool point"
    text = html_text.unescape(html)
    assert f"tool paths magnified ×{scale:g}" in text
    assert f"{options.get('arrow_m_per_N', 0.02):g} m/N" in text
    assert f"<title>{run.name}: tool paths magnified ×{scale:g}" in text


def test_the_push_arrow_is_magenta_and_scaled(recorded):
    _, html = recorded
    found = objects(html)
    shaft, triad_x = material(found["/drake/push/shaft"]), material(found["/drake/reference_pose/x"])
    assert shaft["color"] == color(recording_scene.PUSH_RGBA) != triad_x["color"]
    assert {"/drake/push", "/drake/push/shaft", "/drake/path/measured/now"} <= animated_paths(html)


def test_meshcat_grid_is_replaced_by_a_floor_under_the_base(recorded):
    _, html = recorded
    hidden = {c["path"] for c in commands(html) if c["type"] == "set_property" and c["property"] == "visible"}
    assert {"/Grid", "/Axes"} <= hidden
    transforms = {c["path"]: c["matrix"] for c in commands(html) if c["type"] == "set_transform"}
    floor = np.reshape(transforms["/drake/floor"], (4, 4)).T
    assert np.allclose(floor[:2, 3], 0.0) and -0.1 < floor[2, 3] <= 0.0, "under the base (its cylinder: 8 cm)"


# -- quiet ------------------------------------------------------------------------------------


def test_quiet_meshcat_drops_only_the_listening_line(caplog):
    logger = logging.getLogger("drake")
    filters = list(logger.filters)
    with caplog.at_level(logging.INFO, logger="drake"):
        Meshcat()
        assert "Meshcat listening for connections" in caplog.text, "the control: Drake logs it"
        caplog.clear()
        meshcat = recording.quiet_meshcat()
        assert "Meshcat listening" not in caplog.text
    assert logger.filters == filters, "the filter is removed after the constructor"
    assert meshcat.port() >= 1024


def test_write_recording_prints_nothing(short_run, tmp_path, capfd, caplog):
    scenario, run = short_run
    capfd.readouterr()
    with caplog.at_level(logging.DEBUG):
        recording.write_recording(tmp_path / "quiet.html", run, scenario)
    out, err = capfd.readouterr()
    assert "Meshcat" not in out + err + caplog.text, (out, err, caplog.text)


# -- size -------------------------------------------------------------------------------------


PANDA = panda_urdf()


@pytest.mark.skipif(PANDA is None, reason="example-robot-data (the Franka Panda URDF) is not installed")
def test_the_panda_recording_is_within_5_MB(tmp_path):
    q0 = [0.0, -np.pi / 4, 0.0, -3 * np.pi / 4, 0.0, np.pi / 2, np.pi / 4]
    scenario = loads_scenario(f"""
name: panda_frontal_push
arm: {{model: {PANDA}, tool_frame: panda_hand_tcp, q0_rad: {q0}}}
kernel: {{independent_joints: [panda_joint7], rate_rad_per_s: [0.25876], period_s: 1.0}}
servo: {{force_feedforward: none}}
pushes: [{{direction: frontal, peak_N: 10.0}}]
""")
    run = simulate(scenario)
    path = recording.write_recording(tmp_path / "panda.html", run, scenario)
    assert path.stat().st_size <= 5e6, f"{path.stat().st_size / 1e6:.1f} MB"
    html = path.read_text()
    found = objects(html)
    assert any(p.startswith("/drake/arm/panda_link7/") for p in found), "the arm is drawn"
    assert any(p.startswith("/drake/ghost/panda_link7/") for p in found), "and its ghost"
    assert "/drake/arm/panda_link7" in animated_paths(html)


STL = """solid tet
facet normal 0 0 -1
outer loop
vertex 0 0 0
vertex 0 0.02 0
vertex 0.02 0 0
endloop
endfacet
facet normal 0 -1 0
outer loop
vertex 0 0 0
vertex 0.02 0 0
vertex 0 0 0.02
endloop
endfacet
endsolid tet
"""


def test_stl_meshes_which_meshcat_cannot_show_are_read_as_triangles(tmp_path):
    ascii_stl = tmp_path / "tet.stl"
    ascii_stl.write_text(STL)
    V, F = recording_scene.read_stl(ascii_stl)
    corners = np.array([[0, 0, 0], [0, 0.02, 0], [0.02, 0, 0], [0, 0, 0], [0.02, 0, 0], [0, 0, 0.02]], float)
    assert len(V) == 4 and np.allclose(V[F].reshape(-1, 3), corners)
    binary = tmp_path / "tet_binary.stl"
    normals = np.zeros((2, 3), np.float32)
    records = np.hstack([normals, corners.reshape(2, 9).astype(np.float32)]).tobytes()
    chunks = [records[i * 48 : (i + 1) * 48] + b"\0\0" for i in range(2)]
    binary.write_bytes(b"\0" * 80 + (2).to_bytes(4, "little") + b"".join(chunks))
    V2, F2 = recording_scene.read_stl(binary)
    assert np.allclose(V2[F2].reshape(-1, 3), corners, atol=1e-7)


# -- a real browser ---------------------------------------------------------------------------


def colour_counts(image: np.ndarray) -> dict:
    """Pixels of each of the recording's colours (shaded by the lights, blended for the ghost)."""
    r, g, b = image[..., 0], image[..., 1], image[..., 2]
    return {
        "ghost": int(((r - b > 0.2) & (g - b > 0.12) & (r - g < 0.2) & (r > 0.55)).sum()),
        "theoretical": int(((b - r > 0.4) & (b - g > 0.45) & (b > 0.5)).sum()),  # not the sensor's blue
        "measured": int(((g - r > 0.3) & (g - b > 0.25) & (g > 0.4)).sum()),
        "push": int(((r - g > 0.4) & (b - g > 0.4)).sum()),
    }


@pytest.mark.skipif(
    chromium() is None and not os.environ.get("CI"),
    reason="no Chromium here (Debian package `chromium`); .ci/run installs it",
)
def test_a_screenshot_shows_the_ghost_and_the_magnified_paths(recorded, short_run, tmp_path):
    assert chromium() is not None, "CI must have Chromium (.ci/run installs it)"
    path, _ = recorded
    scenario, run = short_run
    unmagnified = recording.write_recording(tmp_path / "x1.html", run, scenario, path_scale=1.0)
    shown = colour_counts(screenshot(path, tmp_path / "x100.png", tmp_path / "profile_a"))
    plain = colour_counts(screenshot(unmagnified, tmp_path / "x1.png", tmp_path / "profile_b"))
    assert shown["ghost"] > 1500, shown
    for kind in KINDS:  # the ×1 paths are 2 mm long: what remains is the markers, the sensor disc, the triad
        assert shown[kind] > 3 * plain[kind] and shown[kind] - plain[kind] > 300, (kind, shown, plain)
