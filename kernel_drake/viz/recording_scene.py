"""The objects of a recording's scene (`kernel_drake.viz.recording`), drawn into Drake's Meshcat.

* the arm's illustration geometry, drawn by us (not by `MeshcatVisualizer`) so that the same
  geometry serves the animated arm and the translucent ghost of the start configuration. A mesh
  file over `MESH_BUDGET_BYTES` (the Franka Panda's Collada visuals are 0.5–1.7 MB each, inlined
  in the HTML), or an STL file (Drake's Meshcat does not show them: the xArm 7's), is replaced
  by a simplified copy: its triangles (Collada `.dae`, `.obj`, `.stl`) merged on a grid of at
  most `MESH_CELLS` cells across, one triangle mesh per material colour;
* the push arrow, the reference triad, the magnified tool paths as tubes and a floor grid of
  short segments.

Colours: the push arrow is magenta (the triad's x axis is red), the theoretical path blue, the
measured path green, the ghost translucent yellow.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydrake.common.eigen_geometry import AngleAxis
from pydrake.geometry import (
    Box,
    Capsule,
    Cylinder,
    Ellipsoid,
    Mesh,
    Meshcat,
    MeshcatCone,
    ReadObjToTriangleSurfaceMesh,
    Rgba,
    Role,
    Sphere,
)
from pydrake.math import RigidTransform, RotationMatrix

from kernel_drake.robot.model_file import MAX_MESH_BYTES, ModelProblem, read_bounded

PUSH_RGBA = Rgba(0.85, 0.0, 0.85, 1.0)
THEORETICAL_RGBA = Rgba(0.1, 0.25, 1.0, 1.0)
MEASURED_RGBA = Rgba(0.0, 0.75, 0.15, 1.0)
GHOST_RGBA = Rgba(1.0, 0.8, 0.0, 0.45)
READOUT_RGBA = Rgba(0.2, 0.22, 0.3, 1.0)
GRID_RGBA = Rgba(0.35, 0.35, 0.35, 1.0)
DEFAULT_RGBA = Rgba(0.9, 0.9, 0.9, 1.0)
MESH_BUDGET_BYTES = 200_000
MESH_CELLS = (48, 32, 24, 16)  # grid resolutions tried, finest first, until MESH_TRIANGLES fit
MESH_TRIANGLES = 3000


# -- the arm's geometry -----------------------------------------------------------------------


@dataclass(frozen=True)
class Visual:
    """One illustration geometry of the arm: its body, pose in the body, shape and colour, and
    (for a mesh we can read) its triangles as ((vertices k×3 in G, faces m×3, rgb), ...)."""

    body: object
    X_BG: RigidTransform
    shape: object
    rgba: Rgba
    parts: tuple = ()
    replace: bool = False  # the arm is drawn with `parts`, not the file


def _cluster(P: np.ndarray, F: np.ndarray, h: float):
    """Vertex clustering: the vertices merged per cubic cell of size h (their mean), the
    triangles that collapse or repeat dropped."""
    _, inverse, counts = np.unique(np.floor(P / h).astype(np.int64), axis=0, return_inverse=True, return_counts=True)
    inverse = inverse.ravel()
    V = np.zeros((counts.size, 3))
    np.add.at(V, inverse, P)
    G = inverse[F]
    G = G[(G[:, 0] != G[:, 1]) & (G[:, 1] != G[:, 2]) & (G[:, 0] != G[:, 2])]
    _, first = np.unique(np.sort(G, axis=1), axis=0, return_index=True)
    used, G = np.unique(G[np.sort(first)], return_inverse=True)
    return V[used] / counts[used, None], G.reshape(-1, 3).astype(np.int32)


def simplify(parts) -> tuple:
    """The parts ((P, F, rgb), ...) clustered on the finest grid of MESH_CELLS that leaves at
    most MESH_TRIANGLES triangles (the coarsest otherwise)."""
    if not parts:
        return ()
    points = np.concatenate([P for P, _, _ in parts])
    extent = float(np.ptp(points, axis=0).max()) or 1.0
    for cells in MESH_CELLS:
        out = [(*_cluster(P, F, extent / cells), rgb) for P, F, rgb in parts]
        out = [(V, F, rgb) for V, F, rgb in out if len(F)]
        if sum(len(F) for _, F, _ in out) <= MESH_TRIANGLES:
            break
    return tuple(out)


def _floats(element) -> np.ndarray:
    return np.array((element.text or "").split() if element is not None else [], float)


def _node_matrix(node) -> np.ndarray:
    """A Collada <node>'s transform (its <matrix>, <translate>, <rotate>, <scale>, in order)."""
    X = np.eye(4)
    for child in node:
        tag, v, M = child.tag.rsplit("}", 1)[-1], _floats(child), np.eye(4)
        if tag == "matrix":
            M = v.reshape(4, 4)
        elif tag == "translate":
            M[:3, 3] = v
        elif tag == "scale":
            M = np.diag([*v, 1.0])
        elif tag == "rotate":
            M[:3, :3] = RotationMatrix(AngleAxis(np.radians(v[3]), v[:3] / np.linalg.norm(v[:3]))).matrix()
        X = X @ M
    return X


def _dae_triangles(geometry, ref):
    """(material symbol, positions n×3, faces m×3) of a Collada <geometry>'s triangles/polylist."""
    for prim in geometry.iterfind("{*}mesh/*"):
        tag = prim.tag.rsplit("}", 1)[-1]
        if tag not in ("triangles", "polylist"):
            continue
        inputs = prim.findall("{*}input")
        stride = 1 + max(int(i.get("offset", 0)) for i in inputs)
        vertex = next(i for i in inputs if i.get("semantic") == "VERTEX")
        position = ref(ref(vertex.get("source")).find("{*}input[@semantic='POSITION']").get("source"))
        P = _floats(position.find("{*}float_array")).reshape(-1, 3)
        index = _floats(prim.find("{*}p")).astype(int)[int(vertex.get("offset", 0)) :: stride]
        if tag == "polylist":  # fan-triangulate each polygon
            counts = _floats(prim.find("{*}vcount")).astype(int)
            starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
            fans = [(s, s + k, s + k + 1) for s, n in zip(starts, counts) for k in range(1, n - 1)]
            yield prim.get("material"), P, index[np.array(fans, int).reshape(-1, 3)]
        else:
            yield prim.get("material"), P, index.reshape(-1, 3)


def read_dae(path: Path) -> list:
    """The triangles of a Collada file as [(positions n×3 (m), faces m×3, rgb)], with its unit,
    up axis and node transforms applied, one entry per material (its diffuse colour)."""
    data = read_bounded(path, MAX_MESH_BYTES)
    if re.search(rb"<!\s*(DOCTYPE|ENTITY)", data, re.IGNORECASE):
        raise ModelProblem("a <!DOCTYPE> or <!ENTITY> declaration is not accepted")
    root = ET.fromstring(data)
    ids = {e.get("id"): e for e in root.iter() if e.get("id")}

    def ref(url):
        return ids[(url or "").lstrip("#")]

    unit = root.find("{*}asset/{*}unit")
    scale = float(unit.get("meter", "1")) if unit is not None else 1.0
    up = (root.findtext("{*}asset/{*}up_axis") or "Y_UP").strip()
    R_up = {"Z_UP": np.eye(3), "Y_UP": np.array([[1.0, 0, 0], [0, 0, -1], [0, 1, 0]])}[up]

    def color(material_url) -> np.ndarray:
        effect = ref(ref(material_url).find("{*}instance_effect").get("url"))
        rgb = _floats(effect.find(".//{*}diffuse/{*}color"))[:3]
        return rgb if rgb.size == 3 else np.array([0.9, 0.9, 0.9])

    found = []

    def visit(node, X):
        X = X @ _node_matrix(node)
        for instance in node.iterfind("{*}instance_geometry"):
            bound = {i.get("symbol"): i.get("target") for i in instance.iterfind(".//{*}instance_material")}
            for symbol, P, F in _dae_triangles(ref(instance.get("url")), ref):
                found.append((scale * (P @ X[:3, :3].T + X[:3, 3]) @ R_up.T, F, color(bound.get(symbol, symbol))))
        for child in node.iterfind("{*}node"):
            visit(child, X)

    for node in ref(root.find("{*}scene/{*}instance_visual_scene").get("url")).iterfind("{*}node"):
        visit(node, np.eye(4))
    return found


def read_stl(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """The vertices (corners merged) and triangles of a binary or ASCII STL file."""
    data = read_bounded(path, MAX_MESH_BYTES)
    count = int.from_bytes(data[80:84], "little") if len(data) >= 84 else -1
    if len(data) == 84 + 50 * count:  # binary: a normal, three corners, two bytes per triangle
        record = np.dtype([("normal", "<f4", 3), ("corners", "<f4", (3, 3)), ("attribute", "<u2")])
        corners = np.frombuffer(data, record, offset=84)["corners"].reshape(-1, 3)
    else:
        corners = np.array(re.findall(rb"vertex\s+(\S+)\s+(\S+)\s+(\S+)", data)).astype(float).reshape(-1, 3)
    V, F = np.unique(corners.astype(float), axis=0, return_inverse=True)
    return V, F.reshape(-1, 3)


def _mesh_parts(shape, rgba: Rgba) -> tuple[tuple, bool]:
    """The simplified triangles of a Mesh shape (scaled), and whether the arm should be drawn
    with them: its file is over the budget, or an STL (which Drake's Meshcat does not show).
    ((), False) for other shapes; ((), replace) for a mesh we cannot read (drawn as it is)."""
    if not isinstance(shape, Mesh) or not shape.source().is_path():
        return (), False
    path, rgb = Path(shape.source().path()), np.array([rgba.r(), rgba.g(), rgba.b()])
    suffix = path.suffix.lower()
    try:
        replace = path.stat().st_size > MESH_BUDGET_BYTES or suffix == ".stl"
        if suffix == ".dae":
            parts = read_dae(path)
        elif suffix == ".obj":
            mesh = ReadObjToTriangleSurfaceMesh(str(path))
            faces = np.array([[t.vertex(i) for i in range(3)] for t in mesh.triangles()], int)
            parts = [(np.array(mesh.vertices()), faces, rgb)]
        elif suffix == ".stl":
            parts = [(*read_stl(path), rgb)]
        else:
            return (), replace
    except (OSError, ValueError, KeyError, IndexError, AttributeError, RuntimeError, ET.ParseError, ModelProblem):
        return (), replace  # not readable by us: Meshcat gets the file as it is
    s = np.asarray(shape.scale3())
    return simplify([(P * s, F, rgb) for P, F, rgb in parts]), replace


def arm_visuals(arm) -> list[Visual]:
    """The illustration geometries of the arm's bodies (from its SceneGraph)."""
    inspector = arm.scene_graph.model_inspector()
    found = []
    for frame_id in inspector.GetAllFrameIds():
        body = arm.plant.GetBodyFromFrameId(frame_id)
        for g in inspector.GetGeometries(frame_id, Role.kIllustration) if body is not None else []:
            shape = inspector.GetShape(g)
            rgba = inspector.GetIllustrationProperties(g).GetPropertyOrDefault("phong", "diffuse", DEFAULT_RGBA)
            parts, over = _mesh_parts(shape, rgba)
            found.append(Visual(body, inspector.GetPoseInFrame(g), shape, rgba, parts, over))
    return found


def _shrunk(shape, factor: float):
    """A primitive `factor` times smaller about its centre (its frame's origin); other shapes as
    they are."""
    if isinstance(shape, Box):
        return Box(shape.width() * factor, shape.depth() * factor, shape.height() * factor)
    if isinstance(shape, Cylinder):
        return Cylinder(shape.radius() * factor, shape.length() * factor)
    if isinstance(shape, Capsule):
        return Capsule(shape.radius() * factor, shape.length() * factor)
    if isinstance(shape, Ellipsoid):
        return Ellipsoid(shape.a() * factor, shape.b() * factor, shape.c() * factor)
    return Sphere(shape.radius() * factor) if isinstance(shape, Sphere) else shape


def draw_arm(meshcat: Meshcat, prefix: str, visuals: list[Visual], rgba: Rgba | None = None, shrink=1.0) -> list[str]:
    """Each visual at "{prefix}/{body name}/{i}", in its own colours or all in `rgba` (the ghost:
    then simplified meshes wherever we read them), `shrink` times smaller about its centre (the
    ghost: inside the arm where they coincide, so the arm shows its own colours); returns the
    mesh files replaced by simplified copies."""
    replaced = []
    for i, v in enumerate(visuals):
        path = f"{prefix}/{v.body.name()}/{i}"
        if v.parts and (v.replace or rgba is not None):
            if rgba is None:
                replaced.append(Path(v.shape.source().path()).name)
            centre = np.concatenate([V for V, _, _ in v.parts]).mean(axis=0)
            for k, (V, F, rgb) in enumerate(v.parts):
                V = centre + shrink * (V - centre)
                color = rgba or Rgba(*rgb, v.rgba.a())
                meshcat.SetTriangleMesh(f"{path}/{k}", np.asfortranarray(V.T), np.asfortranarray(F.T), color)
        else:
            meshcat.SetObject(path, _shrunk(v.shape, shrink), rgba or v.rgba)
            if rgba is not None and isinstance(v.shape, Mesh):
                meshcat.SetProperty(path, "modulated_opacity", rgba.a())
        meshcat.SetTransform(path, v.X_BG)
    return replaced


def _half_extent(shape) -> np.ndarray:
    """Half the size of a primitive's bounding box along its own axes (zero for other shapes)."""
    if isinstance(shape, Box):
        return np.array([shape.width(), shape.depth(), shape.height()]) / 2
    if isinstance(shape, Cylinder):
        return np.array([shape.radius(), shape.radius(), shape.length() / 2])
    return np.full(3, shape.radius()) if isinstance(shape, Sphere) else np.zeros(3)


def lowest_point(visuals: list[Visual], X_WB: dict) -> float:
    """The lowest z (m, W) of the visuals of the bodies posed in X_WB ({body index: X_WB}): the
    bounding boxes of primitives, the vertices of meshes we read, the origin of other meshes."""
    lows = []
    for v in visuals:
        if int(v.body.index()) in X_WB:
            X = X_WB[int(v.body.index())].multiply(v.X_BG)
            R, p = X.rotation().matrix(), X.translation()
            points = np.concatenate([V for V, _, _ in v.parts]) if v.parts else np.zeros((1, 3))
            lows.append(float((points @ R.T)[:, 2].min() + p[2] - np.abs(R[2]) @ _half_extent(v.shape)))
    return min(lows) if lows else 0.0


# -- the other objects ------------------------------------------------------------------------


def create_arrow(meshcat: Meshcat, path: str, rgba: Rgba = PUSH_RGBA) -> None:
    """A unit-length shaft along +z ending at the origin, and a head at the origin."""
    meshcat.SetObject(f"{path}/shaft", Cylinder(0.006, 1.0), rgba)
    meshcat.SetObject(f"{path}/head", MeshcatCone(0.03, 0.015, 0.015), rgba)
    meshcat.SetProperty(path, "visible", False)


def set_arrow(meshcat: Meshcat, path: str, p_W, f_W, *, m_per_N: float, time=None) -> None:
    """Point the arrow at p_W along the force f_W (N), m_per_N long; hide it when the force is ~0."""
    magnitude = float(np.linalg.norm(f_W))
    kwargs = {} if time is None else {"time_in_recording": time}
    meshcat.SetProperty(path, "visible", magnitude > 1e-3, **kwargs)
    if magnitude <= 1e-3:
        return
    length = m_per_N * magnitude
    R = RotationMatrix.MakeFromOneVector(np.asarray(f_W, float) / magnitude, 2)
    # The cone's apex is at its origin and it opens along +z: turn it to open backwards.
    meshcat.SetTransform(path, RigidTransform(R, p_W), **kwargs)
    meshcat.SetTransform(f"{path}/head", RigidTransform(RotationMatrix.MakeXRotation(np.pi), [0, 0, 0]), **kwargs)
    meshcat.SetTransform(f"{path}/shaft", RigidTransform([0.0, 0.0, -0.03 - length / 2]), **kwargs)
    meshcat.SetProperty(f"{path}/shaft", "scale", [1.0, 1.0, length], **kwargs)


def create_triad(meshcat: Meshcat, path: str, X_WF: RigidTransform, length=0.06, radius=0.003) -> None:
    """An RGB (x, y, z) triad of the frame F."""
    turns = (RotationMatrix.MakeYRotation(np.pi / 2), RotationMatrix.MakeXRotation(-np.pi / 2), RotationMatrix())
    for axis, rgba in enumerate((Rgba(1, 0, 0, 0.8), Rgba(0, 0.7, 0, 0.8), Rgba(0, 0, 1, 0.8))):
        offset = np.zeros(3)
        offset[axis] = length / 2
        meshcat.SetObject(f"{path}/{'xyz'[axis]}", Cylinder(radius, length), rgba)
        meshcat.SetTransform(f"{path}/{'xyz'[axis]}", RigidTransform(turns[axis], offset))
    meshcat.SetTransform(path, X_WF)


def create_floor(meshcat: Meshcat, path: str, center, half_size: float, spacing: float = 0.1) -> None:
    """A square floor grid at `center` (W), drawn as segments one `spacing` long, and Meshcat's
    own grid and axes hidden. Meshcat's grid is lines 20 m long: a line with an end behind the
    camera is not drawn (in headless Chromium at least), which left only the far lines, a sliver
    at shoulder height; short segments are drawn wherever they are in front of the camera."""
    meshcat.SetProperty("/Grid", "visible", False)
    meshcat.SetProperty("/Axes", "visible", False)
    ticks = np.arange(-half_size, half_size + 1e-9, spacing)
    a, b = np.meshgrid(ticks[:-1], ticks, indexing="ij")
    c, d = a + spacing, b
    x0, y0 = np.concatenate([a.ravel(), b.ravel()]), np.concatenate([b.ravel(), a.ravel()])
    x1, y1 = np.concatenate([c.ravel(), d.ravel()]), np.concatenate([d.ravel(), c.ravel()])
    z = np.zeros_like(x0)
    start, end = np.stack([x0, y0, z]), np.stack([x1, y1, z])
    meshcat.SetLineSegments(path, start, end, 1.0, GRID_RGBA)
    meshcat.SetTransform(path, RigidTransform(np.asarray(center, float)))


def _polyline(points, step: float, max_points: int = 300) -> np.ndarray:
    """`points` (n×3) without those closer than `step` to the previous kept one, at most
    `max_points` of them (evenly)."""
    kept = [np.asarray(points[0], float)]
    for p in points[1:]:
        if np.linalg.norm(p - kept[-1]) >= step:
            kept.append(np.asarray(p, float))
    return np.array([kept[i] for i in np.unique(np.linspace(0, len(kept) - 1, min(len(kept), max_points)).astype(int))])


def tube_mesh(P: np.ndarray, radius: float, sides: int = 8):
    """(vertices, faces) of a tube of `radius` along the polyline P (at least two distinct points)."""
    T = np.gradient(P, axis=0)
    T /= np.maximum(np.linalg.norm(T, axis=1, keepdims=True), 1e-12)
    N, n = np.empty_like(P), RotationMatrix.MakeFromOneVector(T[0], 2).matrix()[:, 0]
    for i, t in enumerate(T):  # parallel transport of the normal: no twist
        n = n - (n @ t) * t
        n = n / np.linalg.norm(n) if np.linalg.norm(n) > 1e-9 else RotationMatrix.MakeFromOneVector(t, 2).matrix()[:, 0]
        N[i] = n
    angles = 2 * np.pi * np.arange(sides) / sides
    ring = np.cos(angles)[None, :, None] * N[:, None] + np.sin(angles)[None, :, None] * np.cross(T, N)[:, None]
    V = (P[:, None] + radius * ring).reshape(-1, 3)
    i, k = np.meshgrid(np.arange(len(P) - 1), np.arange(sides), indexing="ij")
    a, b = i * sides + k, i * sides + (k + 1) % sides
    faces = np.concatenate([np.stack([a, a + sides, b], -1), np.stack([b, a + sides, b + sides], -1)], 0)
    return V, faces.reshape(-1, 3).astype(np.int32)


def _dashes(P: np.ndarray, dash: float) -> list[np.ndarray]:
    """The polyline P cut into an odd number of dashes about `dash` long with gaps as long
    (resampled along its length): it begins and ends with a dash."""
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(P, axis=0), axis=1))])
    count = max(1, round(s[-1] / dash)) // 2 * 2 + 1
    step = s[-1] / count
    pieces = []
    for start in 2 * step * np.arange((count + 1) // 2):
        at = np.unique(np.concatenate([[start], s[(s > start) & (s < start + step)], [min(start + step, s[-1])]]))
        pieces.append(np.stack([np.interp(at, s, P[:, j]) for j in range(3)], axis=1))
    return pieces


def create_tube(meshcat: Meshcat, path: str, points, radius: float, rgba: Rgba, dash: float | None = None) -> None:
    """A tube along `points` (n×3, W), dashed if `dash` (m) is given; a sphere where they do not move."""
    P = _polyline(points, radius)
    if len(P) < 2:
        meshcat.SetObject(path, Sphere(radius), rgba)
        meshcat.SetTransform(path, RigidTransform(P[0]))
        return
    meshes = [tube_mesh(piece, radius) for piece in (_dashes(P, dash) if dash else [P])]
    offsets = np.cumsum([0] + [len(V) for V, _ in meshes[:-1]])
    V = np.concatenate([V for V, _ in meshes])
    F = np.concatenate([F + o for (_, F), o in zip(meshes, offsets)]).astype(np.int32)
    meshcat.SetTriangleMesh(path, np.asfortranarray(V.T), np.asfortranarray(F.T), rgba)
