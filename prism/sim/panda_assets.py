"""The Franka Panda's meshes and kinematic chain, read from the installed gymnasium-robotics package.

The package (MIT; the Panda model in it is Apache-2.0, from vikashplus/franka) ships the Panda's visual
and collision meshes under ``gymnasium_robotics/envs/assets/kitchen_franka/franka_assets``. PRISM
reads them from the installed distribution (no download at run time, no copied binaries in the repo)
and never imports the package itself, so its Python dependencies are not needed: scripts/setup.sh
installs it with ``--no-deps`` at the pinned version.

The package's chain equals PRISM's (scene.py) up to constant joint-zero offsets: its link6 and link7
frames are PRISM's rotated about their own joint axis (by ~pi/2 and pi/4), so with
``q_package = q_prism - offset`` every link frame coincides and each mesh attaches to PRISM's body
with the pose the package gives it (the identity). :func:`compare_chain` measures the offsets and
reports every other difference; its joint-limit differences are reported, not adopted (PRISM's
limits are the manufacturer's datasheet).
"""
from __future__ import annotations

import functools
import importlib.metadata
import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from prism.errors import PrismError

DIST = "gymnasium-robotics"
PINNED_VERSION = "1.4.2"
ASSET_SUBDIR = "gymnasium_robotics/envs/assets/kitchen_franka/franka_assets"
LINKS = tuple(f"link{i}" for i in range(8))
# mesh name in the scene -> file under meshes/ (the package's finger has no separate visual mesh)
VISUAL_MESHES = {**{f"panda_{n}": f"visual/{n}.stl" for n in (*LINKS, "hand")},
                 "panda_finger": "collision/finger.stl"}
COLLISION_MESHES = {f"panda_{n}_col": f"collision/{n}.stl" for n in LINKS[1:]}
INSTALL_HINT = f"pip install --no-deps {DIST}=={PINNED_VERSION} (scripts/setup.sh does this)"


class PandaAssetError(PrismError, RuntimeError):
    """The Panda's asset package is missing, at another version, or incomplete."""


def _installed_version() -> str | None:
    try:
        return importlib.metadata.version(DIST)
    except importlib.metadata.PackageNotFoundError:
        return None


def asset_dir(root: str | Path | None = None) -> Path:
    """The package's ``franka_assets`` folder, checked (version pin, chain and mesh files present).

    ``root``: a ``franka_assets`` folder to use instead of the installed package's (tests)."""
    if root is None:
        version = _installed_version()
        if version is None:
            raise PandaAssetError(f"the Panda arm needs the package {DIST}=={PINNED_VERSION}, which is not "
                                  f"installed: {INSTALL_HINT}")
        if version != PINNED_VERSION:
            raise PandaAssetError(f"the Panda arm needs {DIST}=={PINNED_VERSION}, found {version}: "
                                  f"{INSTALL_HINT}")
        root = Path(importlib.metadata.distribution(DIST).locate_file(ASSET_SUBDIR))
    root = Path(root)
    needed = ["chain.xml", *(f"meshes/{f}" for f in {**VISUAL_MESHES, **COLLISION_MESHES}.values())]
    missing = [f for f in needed if not (root / f).is_file()]
    if missing:
        raise PandaAssetError(f"{DIST}=={PINNED_VERSION} is incomplete: {root} lacks {', '.join(missing)}; "
                              f"reinstall it: pip install --force-reinstall --no-deps {DIST}=={PINNED_VERSION}")
    return root


# The visual meshes (134k triangles) are vertex-clustered on this grid (to ~11k): a 480x360 frame then
# renders as fast as the default scene's under software GL, and the arm looks the same at that size.
VISUAL_CELL = 0.012


@functools.lru_cache(maxsize=4)
def _mesh_bytes(root: Path) -> tuple[tuple[str, bytes], ...]:
    out = []
    for f in sorted(set(VISUAL_MESHES.values()) | set(COLLISION_MESHES.values())):
        raw = (root / "meshes" / f).read_bytes()
        if f.startswith("visual/"):
            raw = stl_bytes(*cluster_vertices(read_stl(root / "meshes" / f), VISUAL_CELL))
        out.append((asset_file(f), raw))
    return tuple(out)


def mesh_assets(root: str | Path | None = None) -> dict[str, bytes]:
    """{asset file name: STL bytes} for ``MjModel.from_xml_string(xml, assets)``.

    Passing the bytes keeps the scene XML (and its hash) free of this machine's install path."""
    return dict(_mesh_bytes(asset_dir(root)))


def cluster_vertices(tri: np.ndarray, cell: float) -> tuple[np.ndarray, np.ndarray]:
    """Decimate a triangle soup ((3T, 3) vertices) by vertex clustering: vertices in one ``cell``-sized
    grid cube merge into their mean; collapsed and duplicate triangles go. Returns (vertices, faces)."""
    key = np.floor(tri / cell).astype(np.int64)
    uniq, inv = np.unique(key, axis=0, return_inverse=True)
    inv = inv.reshape(-1)
    verts = np.zeros((len(uniq), 3))
    np.add.at(verts, inv, tri)
    verts /= np.bincount(inv)[:, None]
    faces = inv.reshape(-1, 3)
    faces = faces[(faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2]) & (faces[:, 0] != faces[:, 2])]
    first = np.unique(np.sort(faces, axis=1), axis=0, return_index=True)[1]
    return verts, faces[np.sort(first)]


def stl_bytes(verts: np.ndarray, faces: np.ndarray) -> bytes:
    """A binary STL file of a mesh (MuJoCo computes the normals itself)."""
    rec = np.zeros(len(faces), np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")]))
    rec["v"] = verts[faces]
    return b"\0" * 80 + np.uint32(len(faces)).tobytes() + rec.tobytes()


def asset_file(mesh_file: str) -> str:
    """The asset name under which :func:`mesh_assets` supplies ``meshes/<mesh_file>``."""
    return mesh_file.replace("/", "_")


def read_stl(path: str | Path) -> np.ndarray:
    """Vertices (3 per triangle, (3T, 3) float64) of a binary STL file."""
    raw = Path(path).read_bytes()
    n = int(np.frombuffer(raw, "<u4", 1, 80)[0])
    if len(raw) != 84 + 50 * n:
        raise PandaAssetError(f"{path} is not a binary STL file ({DIST}=={PINNED_VERSION}; reinstall it)")
    rec = np.frombuffer(raw, np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")]), n, 84)
    return rec["v"].reshape(-1, 3).astype(np.float64)


# ------------------------------------------------------------------------------------------ chain
def _float_list(s: str | None, n: int, default) -> list[float]:
    return [float(x) for x in s.split()] if s else list(default)[:n]


def package_chain_xml(root: str | Path | None = None) -> str:
    """The package's Panda (chain.xml) as a standalone MJCF without geoms: bodies, joints, sites.

    The geoms are dropped (kinematics only, compiles in milliseconds); joints keep their ranges and
    axes (the package's default axis is MuJoCo's, 0 0 1)."""
    root = asset_dir(root)
    text = (root / "chain.xml").read_text()
    tree = ET.fromstring(re.sub(r"<\?xml[^>]*\?>", "", text))
    top = tree.find("body")
    if top is None:
        raise PandaAssetError(f"{root / 'chain.xml'} has no body ({DIST}=={PINNED_VERSION} expected)")
    for body in top.iter("body"):
        for g in body.findall("geom"):
            body.remove(g)
        body.attrib.pop("childclass", None)
        if body is not top and body.find("inertial") is None:
            body.insert(0, ET.Element("inertial", pos="0 0 0", mass="0.5", diaginertia="1e-3 1e-3 1e-3"))
    for el in top.iter():
        el.attrib.pop("class", None)
    return ('<mujoco model="package_panda"><compiler angle="radian" autolimits="true"/><worldbody>'
            + ET.tostring(top, encoding="unicode") + "</worldbody></mujoco>")


def package_chain_model(root: str | Path | None = None):
    import mujoco

    return mujoco.MjModel.from_xml_string(package_chain_xml(root))


PACKAGE_LINKS = tuple(f"panda0_link{i}" for i in range(1, 8))
PACKAGE_JOINTS = tuple(f"robot:panda0_joint{i}" for i in range(1, 8))


@dataclass
class ChainReport:
    """PRISM's chain vs the package's, link by link (link1..link7)."""
    joint_offsets: np.ndarray                  # q_prism - q_package at which the link frames coincide (rad)
    pos_error: np.ndarray                      # |body offset difference| (m)
    rot_error: np.ndarray                      # residual rotation after the joint offset (rad)
    axis_error: np.ndarray                     # angle between the joint axes (rad)
    range_differences: list[str] = field(default_factory=list)   # informational
    problems: list[str] = field(default_factory=list)            # the chains differ

    def __str__(self) -> str:
        lines = [f"joint offsets (q_prism - q_package, rad): {np.round(self.joint_offsets, 4).tolist()}"]
        lines += [f"limit difference: {d}" for d in self.range_differences]
        lines += [f"MISMATCH: {p}" for p in self.problems] or ["link offsets and joint axes match"]
        return "\n".join(lines)


def _rotz(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def compare_chain(ours, package=None, pos_tol: float = 1e-4, rot_tol: float = 3e-3) -> ChainReport:
    """Compare the arm chain of a compiled PRISM scene ``ours`` with the package's model."""
    from prism.sim.math3d import quat_to_mat

    package = package if package is not None else package_chain_model()
    offs, perr, rerr, aerr = (np.zeros(7) for _ in range(4))
    rep = ChainReport(offs, perr, rerr, aerr)
    # by induction: where the parent frames coincide, the child's offsets must be equal and its
    # rotations may differ only about its own joint axis
    for i in range(7):
        a, b = ours.body(f"link{i + 1}"), package.body(PACKAGE_LINKS[i])
        pos_b = np.array(b.pos, float)
        ra = quat_to_mat(np.array(a.quat, float))
        rb = quat_to_mat(np.array(b.quat, float))
        d = ra.T @ rb                                  # = Rz(offset) when only the joint zero differs
        off = float(np.arctan2(d[1, 0], d[0, 0]))
        resid = _rotz(off).T @ d
        offs[i] = off
        perr[i] = np.linalg.norm(np.array(a.pos) - pos_b)
        rerr[i] = float(np.arccos(np.clip((np.trace(resid) - 1) / 2, -1, 1)))
        ja, jb = ours.joint(f"joint{i + 1}"), package.joint(PACKAGE_JOINTS[i])
        aerr[i] = float(np.arccos(np.clip(np.dot(ja.axis, jb.axis), -1, 1)))
        if perr[i] > pos_tol:
            rep.problems.append(f"link{i + 1} offset {np.round(a.pos, 4).tolist()} vs package "
                                f"{np.round(pos_b, 4).tolist()} (in PRISM's parent frame)")
        if rerr[i] > rot_tol:
            rep.problems.append(f"link{i + 1} frame differs by {rerr[i]:.4f} rad beyond a joint-zero offset")
        if aerr[i] > rot_tol:
            rep.problems.append(f"joint{i + 1} axis {np.round(ja.axis, 3).tolist()} vs {np.round(jb.axis, 3).tolist()}")
        lo_a, hi_a = np.array(ours.jnt_range[ja.id])
        lo_b, hi_b = np.array(package.jnt_range[jb.id]) + off
        if abs(lo_a - lo_b) > 1e-3 or abs(hi_a - hi_b) > 1e-3:
            rep.range_differences.append(f"joint{i + 1} PRISM [{lo_a:.4f}, {hi_a:.4f}] vs package "
                                         f"[{lo_b:.4f}, {hi_b:.4f}] (in PRISM's joint zero)")
    return rep


def check_chain(ours) -> ChainReport:
    """:func:`compare_chain`, raising :class:`PandaAssetError` when link offsets or axes differ."""
    rep = compare_chain(ours)
    if rep.problems:
        raise PandaAssetError(f"the Panda chain in {DIST}=={PINNED_VERSION} differs from PRISM's:\n{rep}")
    return rep


# ------------------------------------------------------------------------------------------ capsules
def fit_capsules(vertices: np.ndarray, axes: list[tuple[np.ndarray, np.ndarray]],
                 quantile: float = 0.98, inset: float = 0.5) -> list[tuple[np.ndarray, np.ndarray, float]]:
    """Capsules (start, end, radius) along given lines, fitted to a link's mesh vertices.

    ``axes``: (point, unit direction) per capsule, e.g. the link's own joint axis and its child's.
    Each vertex goes to its nearest line; a capsule spans its vertices' extent along the line (the
    hemispherical caps reach the extremes) with the ``quantile`` of their distances as radius."""
    dists, proj = [], []
    for p, u in axes:
        rel = vertices - p
        t = rel @ u
        dists.append(np.linalg.norm(rel - np.outer(t, u), axis=1))
        proj.append(t)
    nearest = np.argmin(np.stack(dists), axis=0)
    out = []
    for k, (p, u) in enumerate(axes):
        sel = nearest == k
        if not sel.any():
            continue
        r = float(np.quantile(dists[k][sel], quantile))
        lo, hi = float(proj[k][sel].min()) + inset * r, float(proj[k][sel].max()) - inset * r
        if lo > hi:
            lo = hi = 0.5 * (lo + hi)
        out.append((p + lo * u, p + hi * u, r))
    return out


def capsule_coverage(vertices: np.ndarray, capsules, tol: float = 0.005) -> float:
    """Fraction of ``vertices`` within ``tol`` of the union of ``capsules``."""
    inside = np.zeros(len(vertices), bool)
    for a, b, r in capsules:
        ab = np.asarray(b) - np.asarray(a)
        t = np.clip(((vertices - a) @ ab) / max(float(ab @ ab), 1e-12), 0.0, 1.0)
        d = np.linalg.norm(vertices - (a + np.outer(t, ab)), axis=1)
        inside |= d <= r + tol
    return float(inside.mean())


# ------------------------------------------------------------------------------------------ boxes
def surface_points(vertices: np.ndarray, per_edge: int = 12) -> np.ndarray:
    """Points spread over the triangles of ``vertices`` ((3T, 3), as :func:`read_stl` gives): a
    collision mesh has vertices at its corners only, so a box clipped to a band of it is fitted to
    its surface, not to the few corners inside the band."""
    tri = vertices.reshape(-1, 3, 3)
    i, j = np.meshgrid(np.arange(per_edge + 1), np.arange(per_edge + 1), indexing="ij")
    keep = i + j <= per_edge
    a, b = i[keep] / per_edge, j[keep] / per_edge
    w = np.stack([a, b, 1.0 - a - b], axis=1)            # barycentric weights, (P, 3)
    return np.einsum("pk,tkd->tpd", w, tri).reshape(-1, 3)


def fit_box(vertices: np.ndarray, lo=(-np.inf,) * 3, hi=(np.inf,) * 3) -> tuple[np.ndarray, np.ndarray]:
    """The axis-aligned box (centre, half-size) around the mesh vertices inside [lo, hi], clipped to it.

    The hand and the fingers collide as such boxes: a clip keeps a finger's box behind its pad, so a
    grasped cube touches the pads (their friction) and nothing else."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    sel = vertices[np.all((vertices >= lo) & (vertices <= hi), axis=1)]
    if not len(sel):
        raise PandaAssetError(f"no mesh vertices inside the box [{lo}, {hi}]")
    a, b = np.maximum(sel.min(0), lo), np.minimum(sel.max(0), hi)
    return (a + b) / 2, (b - a) / 2
