#!/usr/bin/env python3
"""Convert a vrc JSON scene (docs/scene-format.md) to a Mitsuba 3 scene dict and render it.

Used as a module (scripts/make_references.py, bench/bench_mitsuba.py) and as a CLI:

    python3 scripts/mitsuba_scene.py SCENE.json --spp 1024 -o out.exr
    python3 scripts/mitsuba_scene.py SCENE.json --print-dict        # the dict, no rendering
    python3 scripts/mitsuba_scene.py --verify-conventions           # numerical convention checks
    python3 scripts/mitsuba_scene.py SCENE.json --xml out.xml       # a Mitsuba 3 XML file vrc reads back

Mapping (see tests/data/README.md for what was verified and how):
  * integrator volpath, max_depth -1 (unlimited), rr_depth 5, hide_emitters false;
  * film hdrfilm, rgb, float32, box reconstruction filter (uniform jitter inside each pixel);
  * sensor perspective, fov_axis "x", look_at(origin, target, up), near_clip 1e-4 (Mitsuba starts
    camera rays at the near plane; inside fog a 1 cm default would drop that slab of medium);
    sensor "medium" = the innermost medium whose boundary contains the camera;
  * rectangle -> "rectangle" with to_world columns (u, v, normalize(u x v), center);
    box -> "cube" scaled by the half extents; sphere -> analytic "sphere"; obj -> "obj" with
    face_normals (flat, like vrc's triangles) and to_world = translate * scale;
  * diffuse BSDF with reflectance = albedo, wrapped in "twosided" (both faces reflect; see README);
    an emissive shape becomes an "area" emitter (one-sided, front = normal side) with a "null" BSDF
    plus a non-emissive copy of the shape a tiny distance behind it (opposite the emitting side)
    that carries the diffuse BSDF, i.e. the emitter's reflection and occlusion. With the BSDF on the
    emitter itself (--emitter-bsdf, the old mapping), volpath's shadow rays that cross a medium
    boundary near the emitter hit the emitter and are blocked by its BSDF: light is lost (README);
  * media: "homogeneous" (sigma_t, written as sigma_t / scale with scale = max(1, max channel) because
    Mitsuba wants RGB sigma_t in [0, 1]; albedo; phase "hg" or "isotropic"), boundary shape with a
    "null" BSDF, interior = the medium, exterior = the medium it sits in (nesting);
    surfaces declare no media: Mitsuba's volpath then keeps the path's current medium at them
    (checked: same result as declaring the surrounding medium; --assign-surface-media does that);
  * lights: point (intensity), spot (intensity, cutoff_angle, beam_width, to_world look_at from
    position toward position + direction), directional (irradiance, direction); cosine -> error.
"""
import argparse
import json
import math
import os
import sys
import time

import numpy as np

DEFAULT_VARIANT = "llvm_ad_rgb"
FALLBACK_VARIANT = "scalar_rgb"
DEFAULT_LIBLLVM = "/usr/lib/x86_64-linux-gnu/libLLVM.so.19.1"
NEAR_CLIP = 1e-4
FAR_CLIP = 1e6
# Largest number of camera paths handed to one mi.render() call (memory of the llvm wavefront).
MAX_PATHS_PER_PASS = 1 << 22

_mi = None


class SceneError(ValueError):
    """A vrc scene that is malformed or that this converter cannot express in Mitsuba."""


# ---------------------------------------------------------------------------------------------
# Mitsuba set-up
# ---------------------------------------------------------------------------------------------

def setup_mitsuba(variant=DEFAULT_VARIANT):
    """Imports mitsuba (setting DRJIT_LIBLLVM_PATH first for llvm variants) and selects variant."""
    global _mi
    if variant.startswith("llvm") and "DRJIT_LIBLLVM_PATH" not in os.environ:
        if os.path.exists(DEFAULT_LIBLLVM):
            os.environ["DRJIT_LIBLLVM_PATH"] = DEFAULT_LIBLLVM
    import mitsuba as mi
    if mi.variant() != variant:
        mi.set_variant(variant)
    _mi = mi
    return mi


def _mitsuba():
    if _mi is None:
        raise RuntimeError("call setup_mitsuba() first")
    return _mi


# ---------------------------------------------------------------------------------------------
# vrc scene parsing (defaults and key checks follow docs/scene-format.md)
# ---------------------------------------------------------------------------------------------

_MATERIAL_KEYS = {"albedo", "emission", "name"}
_SHAPE_KEYS = {
    "rectangle": {"center", "u", "v"},
    "box": {"min", "max"},
    "sphere": {"center", "radius", "segments"},
    "obj": {"file", "translate", "scale"},
}


def _check_keys(obj, allowed, where):
    if not isinstance(obj, dict):
        raise SceneError(f"{where}: expected an object")
    for k in obj:
        if k not in allowed:
            raise SceneError(f"{where}: unknown key '{k}'")


def _vec3(x, where):
    if not (isinstance(x, (list, tuple)) and len(x) == 3 and
            all(isinstance(c, (int, float)) and not isinstance(c, bool) for c in x)):
        raise SceneError(f"{where}: expected [x, y, z]")
    v = np.array(x, dtype=np.float64)
    if not np.all(np.isfinite(v)):
        raise SceneError(f"{where}: not finite")
    return v


def _colour(x, where):
    if isinstance(x, (int, float)) and not isinstance(x, bool):
        c = np.array([x, x, x], dtype=np.float64)
    else:
        c = _vec3(x, where)
    if not np.all(np.isfinite(c)) or np.any(c < 0):
        raise SceneError(f"{where}: colour must be finite and >= 0")
    return c


def _number(x, where):
    if not isinstance(x, (int, float)) or isinstance(x, bool) or not math.isfinite(x):
        raise SceneError(f"{where}: expected a finite number")
    return float(x)


def _normalize(v):
    n = np.linalg.norm(v)
    if n == 0:
        raise SceneError("zero-length vector")
    return v / n


def load_obj_triangles(path):
    """Vertices (N,3) and triangles (M,3) of a Wavefront OBJ; polygons are fanned (like vrc)."""
    verts, tris = [], []
    with open(path, "r") as f:
        for line in f:
            parts = line.split()
            if not parts:
                continue
            if parts[0] == "v":
                verts.append([float(p) for p in parts[1:4]])
            elif parts[0] == "f":
                idx = []
                for p in parts[1:]:
                    i = int(p.split("/")[0])
                    idx.append(i - 1 if i > 0 else len(verts) + i)
                for k in range(1, len(idx) - 1):
                    tris.append([idx[0], idx[k], idx[k + 1]])
    return np.array(verts, dtype=np.float64).reshape(-1, 3), np.array(tris, dtype=np.int64).reshape(-1, 3)


def _parse_shape(d, where, base_dir, with_material):
    if not isinstance(d, dict) or "type" not in d:
        raise SceneError(f"{where}: shape needs a 'type'")
    t = d["type"]
    if t not in _SHAPE_KEYS:
        raise SceneError(f"{where}: unknown shape type '{t}'")
    allowed = {"type"} | _SHAPE_KEYS[t] | (_MATERIAL_KEYS if with_material else set())
    _check_keys(d, allowed, where)
    s = {"type": t, "name": d.get("name", "")}
    if t == "rectangle":
        for k in ("center", "u", "v"):
            if k not in d:
                raise SceneError(f"{where}: rectangle needs '{k}'")
        s["center"] = _vec3(d["center"], where + ".center")
        s["u"] = _vec3(d["u"], where + ".u")
        s["v"] = _vec3(d["v"], where + ".v")
        if np.linalg.norm(np.cross(s["u"], s["v"])) == 0:
            raise SceneError(f"{where}: degenerate rectangle (u parallel to v)")
    elif t == "box":
        s["min"] = _vec3(d.get("min", [0, 0, 0]), where + ".min")
        s["max"] = _vec3(d.get("max", [1, 1, 1]), where + ".max")
        if not np.all(s["min"] < s["max"]):
            raise SceneError(f"{where}: box needs min < max")
    elif t == "sphere":
        s["center"] = _vec3(d.get("center", [0, 0, 0]), where + ".center")
        s["radius"] = _number(d.get("radius", 1.0), where + ".radius")
        s["segments"] = int(d.get("segments", 48))
        if s["radius"] <= 0:
            raise SceneError(f"{where}: radius must be > 0")
    elif t == "obj":
        if "file" not in d:
            raise SceneError(f"{where}: obj needs 'file'")
        path = d["file"]
        if not os.path.isabs(path):
            path = os.path.join(base_dir, path)
        s["file"] = os.path.abspath(path)
        s["translate"] = _vec3(d.get("translate", [0, 0, 0]), where + ".translate")
        sc = d.get("scale", 1.0)
        s["scale"] = _colour(sc, where + ".scale") if isinstance(sc, (int, float)) else _vec3(sc, where + ".scale")
        v, tris = load_obj_triangles(s["file"])
        s["vertices"] = v * s["scale"] + s["translate"]
        s["triangles"] = tris
    if with_material:
        s["albedo"] = _colour(d.get("albedo", 0.5), where + ".albedo")
        s["emission"] = _colour(d.get("emission", 0.0), where + ".emission")
        if np.any(s["albedo"] > 1):
            raise SceneError(f"{where}: albedo must be in [0, 1]")
    return s


def parse_vrc_scene(data, base_dir="."):
    """Parses a vrc scene (dict from JSON) into plain Python/numpy data with defaults applied."""
    _check_keys(data, {"camera", "shapes", "media", "lights"}, "scene")
    cam_d = data.get("camera", {})
    _check_keys(cam_d, {"origin", "target", "up", "fov", "width", "height"}, "camera")
    cam = {
        "origin": _vec3(cam_d.get("origin", [0, 0, 5]), "camera.origin"),
        "target": _vec3(cam_d.get("target", [0, 0, 0]), "camera.target"),
        "up": _vec3(cam_d.get("up", [0, 1, 0]), "camera.up"),
        "fov": _number(cam_d.get("fov", 45), "camera.fov"),
        "width": int(cam_d.get("width", 64)),
        "height": int(cam_d.get("height", 64)),
    }
    fwd = cam["target"] - cam["origin"]
    if np.linalg.norm(fwd) == 0:
        raise SceneError("camera: origin equals target")
    if np.linalg.norm(np.cross(_normalize(fwd), cam["up"])) < 1e-6:
        raise SceneError("camera: up is parallel to the view direction")
    if not 0 < cam["fov"] < 180:
        raise SceneError("camera.fov must be in (0, 180)")
    shapes = [_parse_shape(s, f"shapes[{i}]", base_dir, True) for i, s in enumerate(data.get("shapes", []))]
    media = []
    for i, m in enumerate(data.get("media", [])):
        where = f"media[{i}]"
        _check_keys(m, {"name", "type", "sigma_t", "albedo", "g", "shape", "density", "transform"}, where)
        kind = m.get("type", "homogeneous")
        if kind not in ("homogeneous", "heterogeneous"):
            raise SceneError(f"{where}: unknown medium type '{kind}'")
        med = {
            "name": m.get("name", ""),
            "type": kind,
            "sigma_t": _colour(m.get("sigma_t", 1.0), where + ".sigma_t"),
            "albedo": _colour(m.get("albedo", 0.8), where + ".albedo"),
            "g": _number(m.get("g", 0.0), where + ".g"),
        }
        if kind == "heterogeneous":
            med["grid"] = load_density_grid(m, where, base_dir)
            lo, hi = med["grid"]["lo"], med["grid"]["hi"]
            default_shape = {"type": "box", "min": lo.tolist(), "max": hi.tolist()}
            med["shape"] = _parse_shape(m.get("shape", default_shape), where + ".shape", base_dir, False)
        else:
            if "shape" not in m:
                raise SceneError(f"{where}: needs 'shape'")
            med["shape"] = _parse_shape(m["shape"], where + ".shape", base_dir, False)
        if med["shape"]["type"] == "rectangle":
            raise SceneError(f"{where}.shape: a medium needs a closed shape (box, sphere, obj)")
        if not -1 < med["g"] < 1:
            raise SceneError(f"{where}.g must be in (-1, 1)")
        if np.any(med["albedo"] > 1):
            raise SceneError(f"{where}.albedo must be in [0, 1]")
        media.append(med)
    lights = []
    for i, l in enumerate(data.get("lights", [])):
        where = f"lights[{i}]"
        t = l.get("type")
        keys = {"point": {"position", "intensity"},
                "cosine": {"position", "direction", "target", "intensity"},
                "spot": {"position", "direction", "target", "intensity", "cutoff_angle", "beam_width"},
                "directional": {"direction", "irradiance"},
                "constant": {"radiance"}}
        if t not in keys:
            raise SceneError(f"{where}: unknown light type '{t}'")
        _check_keys(l, keys[t] | {"type"}, where)
        L = {"type": t}
        if t in ("point", "cosine", "spot"):
            L["position"] = _vec3(l.get("position", [0, 0, 0]), where + ".position")
            L["intensity"] = _colour(l.get("intensity", 1.0), where + ".intensity")
        if t in ("cosine", "spot"):
            if "target" in l:
                L["direction"] = _normalize(_vec3(l["target"], where + ".target") - L["position"])
            else:
                L["direction"] = _normalize(_vec3(l.get("direction", [0, -1, 0]), where + ".direction"))
        if t == "spot":
            L["cutoff_angle"] = _number(l.get("cutoff_angle", 20.0), where + ".cutoff_angle")
            L["beam_width"] = _number(l.get("beam_width", 0.75 * L["cutoff_angle"]), where + ".beam_width")
            if not 0 < L["cutoff_angle"] <= 90:
                raise SceneError(f"{where}.cutoff_angle must be in (0, 90]")
            if not 0 <= L["beam_width"] <= L["cutoff_angle"]:
                raise SceneError(f"{where}.beam_width must be in [0, cutoff_angle]")
        if t == "directional":
            L["direction"] = _normalize(_vec3(l.get("direction", [0, -1, 0]), where + ".direction"))
            L["irradiance"] = _colour(l.get("irradiance", 1.0), where + ".irradiance")
        if t == "constant":
            L["radiance"] = _colour(l.get("radiance", 1.0), where + ".radiance")
        lights.append(L)
    return {"camera": cam, "shapes": shapes, "media": media, "lights": lights}


def load_density_grid(m, where, base_dir):
    """The density grid of a heterogeneous vrc medium as a dense numpy array (z, y, x) over the
    cells of its active voxels, with their world box after the medium's transform. The .vdb is
    converted by vrc-smoke --to-vol (axis-aligned grids; env VRC_SMOKE or build/vrc-smoke)."""
    import subprocess
    import tempfile
    dens = m.get("density")
    if not isinstance(dens, dict) or "file" not in dens:
        raise SceneError(f"{where}.density: needs 'file'")
    path = dens["file"] if os.path.isabs(dens["file"]) else os.path.join(base_dir, dens["file"])
    tool = os.environ.get("VRC_SMOKE") or os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "build",
                                                        "vrc-smoke")
    with tempfile.TemporaryDirectory() as tmp:
        vol = os.path.join(tmp, "grid.vol")
        cmd = [tool, "--to-vol", path, "-o", vol] + (["--grid", dens["grid"]] if "grid" in dens else [])
        subprocess.run(cmd, check=True)
        raw = open(vol, "rb").read()
    header = np.frombuffer(raw[4:24], dtype=np.int32)
    nx, ny, nz = int(header[1]), int(header[2]), int(header[3])
    box = np.frombuffer(raw[24:48], dtype=np.float32).astype(np.float64)
    data = np.frombuffer(raw[48:], dtype=np.float32).reshape(nz, ny, nx).copy()
    t = m.get("transform", {})
    sc = t.get("scale", 1.0)
    sc = np.array([sc, sc, sc] if isinstance(sc, (int, float)) else sc, dtype=np.float64)
    tr = np.array(t.get("translate", [0, 0, 0]), dtype=np.float64)
    return {"data": data, "lo": box[:3] * sc + tr, "hi": box[3:] * sc + tr}


def load_vrc_scene(path):
    with open(path, "r") as f:
        data = json.load(f)
    return parse_vrc_scene(data, os.path.dirname(os.path.abspath(path)))


# ---------------------------------------------------------------------------------------------
# Geometry: bounds and point containment (to find the medium around the camera and each shape)
# ---------------------------------------------------------------------------------------------

def shape_bounds(s):
    t = s["type"]
    if t == "rectangle":
        c, u, v = s["center"], s["u"], s["v"]
        corners = np.array([c + a * u + b * v for a in (-1, 1) for b in (-1, 1)])
        return corners.min(0), corners.max(0)
    if t == "box":
        return s["min"], s["max"]
    if t == "sphere":
        return s["center"] - s["radius"], s["center"] + s["radius"]
    return s["vertices"].min(0), s["vertices"].max(0)


def _ray_parity_inside(p, verts, tris):
    """Point-in-closed-mesh by the parity of crossings along a fixed, slightly skewed ray."""
    d = _normalize(np.array([1.0, 0.3712, 0.1931]))
    v0, v1, v2 = verts[tris[:, 0]], verts[tris[:, 1]], verts[tris[:, 2]]
    e1, e2 = v1 - v0, v2 - v0
    pv = np.cross(d, e2)
    det = np.einsum("ij,ij->i", e1, pv)
    ok = np.abs(det) > 1e-14
    inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
    tv = p - v0
    uu = np.einsum("ij,ij->i", tv, pv) * inv
    qv = np.cross(tv, e1)
    vv = (qv @ d) * inv
    tt = np.einsum("ij,ij->i", e2, qv) * inv
    hit = ok & (uu >= 0) & (vv >= 0) & (uu + vv <= 1) & (tt > 0)
    return int(hit.sum()) % 2 == 1


def point_inside(s, p):
    t = s["type"]
    if t == "box":
        return bool(np.all(p > s["min"]) and np.all(p < s["max"]))
    if t == "sphere":
        return bool(np.linalg.norm(p - s["center"]) < s["radius"])
    if t == "obj":
        lo, hi = shape_bounds(s)
        if np.any(p < lo) or np.any(p > hi):
            return False
        return _ray_parity_inside(p, s["vertices"], s["triangles"])
    return False


def _volume(s):
    lo, hi = shape_bounds(s)
    return float(np.prod(hi - lo))


def innermost_medium(media, p, exclude=None):
    """Index of the smallest medium whose boundary contains p (None: vacuum)."""
    best, best_vol = None, math.inf
    for i, m in enumerate(media):
        if i == exclude:
            continue
        if point_inside(m["shape"], p):
            vol = _volume(m["shape"])
            if vol < best_vol:
                best, best_vol = i, vol
    return best


def _shape_medium(media, s):
    lo, hi = shape_bounds(s)
    return innermost_medium(media, 0.5 * (lo + hi))


# ---------------------------------------------------------------------------------------------
# vrc scene -> Mitsuba dict
# ---------------------------------------------------------------------------------------------

def _rgb(c):
    return {"type": "rgb", "value": [float(x) for x in c]}


def _matrix(cols, translation):
    m = np.eye(4)
    for j, c in enumerate(cols):
        m[:3, j] = c
    m[:3, 3] = translation
    return _mitsuba().ScalarTransform4f(m.tolist())


def vrc_sphere_mesh(center, radius, segments=48):
    """The triangle mesh vrc builds for a sphere (lib/scene/shapes.cpp make_sphere): poles on +-y,
    `segments` longitude steps, segments/2 latitude bands, vertices on the sphere, CCW outward."""
    lon, lat = segments, max(2, segments // 2)
    pts = [[0.0, radius, 0.0]]
    for j in range(1, lat):
        th = math.pi * j / lat
        for k in range(lon):
            ph = 2 * math.pi * k / lon
            pts.append([radius * math.sin(th) * math.cos(ph), radius * math.cos(th),
                        radius * math.sin(th) * math.sin(ph)])
    pts.append([0.0, -radius, 0.0])
    south = len(pts) - 1
    ring = lambda j, k: 1 + (j - 1) * lon + (k % lon)
    tris = [[0, ring(1, k + 1), ring(1, k)] for k in range(lon)]
    for j in range(1, lat - 1):
        for k in range(lon):
            a, b, c, d = ring(j, k), ring(j, k + 1), ring(j + 1, k), ring(j + 1, k + 1)
            tris += [[a, b, d], [a, d, c]]
    tris += [[south, ring(lat - 1, k), ring(lat - 1, k + 1)] for k in range(lon)]
    return np.array(pts) + np.asarray(center, dtype=np.float64), np.array(tris, dtype=np.int64)


_tmpdir = None


def _write_ply(verts, tris):
    """Binary little-endian PLY in a per-process temporary folder; returns its path."""
    global _tmpdir
    import atexit
    import shutil
    import tempfile
    if _tmpdir is None:
        _tmpdir = tempfile.mkdtemp(prefix="vrc_mitsuba_")
        atexit.register(shutil.rmtree, _tmpdir, True)
    path = os.path.join(_tmpdir, f"mesh_{len(os.listdir(_tmpdir))}.ply")
    header = ("ply\nformat binary_little_endian 1.0\n"
              f"element vertex {len(verts)}\nproperty float x\nproperty float y\nproperty float z\n"
              f"element face {len(tris)}\nproperty list uchar int vertex_indices\nend_header\n")
    faces = np.zeros(len(tris), dtype=[("n", "u1"), ("i", "<i4", (3,))])
    faces["n"] = 3
    faces["i"] = tris
    with open(path, "wb") as f:
        f.write(header.encode("ascii"))
        f.write(np.asarray(verts, dtype="<f4").tobytes())
        f.write(faces.tobytes())
    return path


def _mi_shape_geometry(s, sphere_mode="analytic"):
    mi = _mitsuba()
    T = mi.ScalarTransform4f
    t = s["type"]
    if t == "sphere" and sphere_mode == "mesh":
        v, f = vrc_sphere_mesh(s["center"], s["radius"], s.get("segments", 48))
        return {"type": "ply", "filename": _write_ply(v, f), "face_normals": True}
    if t == "rectangle":
        n = _normalize(np.cross(s["u"], s["v"]))
        return {"type": "rectangle", "to_world": _matrix([s["u"], s["v"], n], s["center"])}
    if t == "box":
        c = 0.5 * (s["min"] + s["max"])
        h = 0.5 * (s["max"] - s["min"])
        return {"type": "cube", "to_world": T().translate(c.tolist()) @ T().scale(h.tolist())}
    if t == "sphere":
        return {"type": "sphere", "center": s["center"].tolist(), "radius": float(s["radius"])}
    return {"type": "obj", "filename": s["file"], "face_normals": True,
            "to_world": T().translate(s["translate"].tolist()) @ T().scale(np.asarray(s["scale"]).tolist())}


def occluder_offset(s):
    """How far behind an emitting shape its occluder copy sits (emitter_occluder_geometry): ten times
    the offset Mitsuba's spawn_ray gives a ray leaving a surface, (1 + max|p|) * RayEpsilon with
    RayEpsilon = 1500 * 2^-24 = 8.9e-5, so a ray that passes through the null-BSDF emitter cannot
    start beyond the occluder."""
    lo, hi = shape_bounds(s)
    return 10.0 * (1.0 + float(np.max(np.abs(np.concatenate([lo, hi]))))) * (1500.0 * 2.0 ** -24)


def emitter_occluder_geometry(s, sphere_mode="analytic"):
    """Mitsuba geometry of the non-emissive copy of emitting shape s, moved a tiny distance
    (occluder_offset) to the side opposite its emitting side: a rectangle moves along -normal, a box
    and a sphere shrink by that distance, an obj mesh moves each vertex against its (area-weighted)
    vertex normal. It carries the emitter's diffuse reflection and its occlusion; the emitter itself
    gets a null BSDF (see to_mitsuba_dict)."""
    mi = _mitsuba()
    T = mi.ScalarTransform4f
    t = s["type"]
    dlt = occluder_offset(s)
    if t == "rectangle":
        n = _normalize(np.cross(s["u"], s["v"]))
        return _mi_shape_geometry(dict(s, center=s["center"] - dlt * n), sphere_mode)
    if t == "box":
        if np.any(s["max"] - s["min"] <= 4 * dlt):
            raise SceneError(f"emissive box '{s['name']}' is too thin for its occluder copy")
        return _mi_shape_geometry(dict(s, min=s["min"] + dlt, max=s["max"] - dlt), sphere_mode)
    if t == "sphere":
        if s["radius"] <= 4 * dlt:
            raise SceneError(f"emissive sphere '{s['name']}' is too small for its occluder copy")
        return _mi_shape_geometry(dict(s, radius=s["radius"] - dlt), sphere_mode)
    v, f = s["vertices"], s["triangles"]
    fn = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])  # area-weighted face normals
    vn = np.zeros_like(v)
    for k in range(3):
        np.add.at(vn, f[:, k], fn)
    ln = np.linalg.norm(vn, axis=1, keepdims=True)
    vn = np.where(ln > 0, vn / np.where(ln > 0, ln, 1.0), 0.0)
    return {"type": "ply", "filename": _write_ply(v - dlt * vn, f), "face_normals": True}


def to_mitsuba_dict(scene, spp=64, max_depth=-1, rr_depth=5, two_sided=True, seed=0, sphere_mode="analytic",
                    surface_media=False, emitter_bsdf=False):
    """Mitsuba 3 scene dict of a parsed vrc scene (parse_vrc_scene). Needs setup_mitsuba().
    sphere_mode "analytic": Mitsuba's exact sphere; "mesh": vrc's tessellation (vrc_sphere_mesh).
    emitter_bsdf False (default): an emitting shape gets a null BSDF and a non-emissive copy just
    behind it (emitter_occluder_geometry) with the diffuse BSDF; True: the old mapping, the diffuse
    BSDF on the emitter itself, which makes volpath lose part of the light the emitter sends into
    media (tests/data/README.md)."""
    mi = _mitsuba()
    T = mi.ScalarTransform4f
    cam = scene["camera"]
    media = scene["media"]
    d = {"type": "scene",
         "integrator": {"type": "volpath", "max_depth": int(max_depth), "rr_depth": int(rr_depth),
                        "hide_emitters": False}}
    mid = [f"medium_{i}" for i in range(len(media))]
    ref = lambda i: {"type": "ref", "id": mid[i]}
    for i, m in enumerate(media):
        phase = {"type": "isotropic"} if m["g"] == 0 else {"type": "hg", "g": float(m["g"])}
        # Mitsuba's RGB sigma_t is a reflectance-type spectrum that must lie in [0, 1], so a medium
        # denser than 1/m is written as sigma_t / scale with scale = its largest channel.
        scale = max(1.0, float(np.max(m["sigma_t"])))
        if m["type"] == "heterogeneous":
            # sigma_t(x) = sigma_t (RGB) * density(x): an RGB grid normalised to at most 1, times
            # scale; voxel centres at the cell centres of the box, trilinear (Mitsuba's gridvolume).
            g = m["grid"]
            rgb = g["data"][..., None] * m["sigma_t"][None, None, None, :]
            scale = max(float(rgb.max()), 1e-30)
            box = T().translate(g["lo"].tolist()).scale((g["hi"] - g["lo"]).tolist())
            d[mid[i]] = {"type": "heterogeneous", "albedo": _rgb(m["albedo"]), "scale": scale, "phase": phase,
                         "sigma_t": {"type": "gridvolume", "grid": mi.VolumeGrid((rgb / scale).astype(np.float32)),
                                     "to_world": box}}
            continue
        d[mid[i]] = {"type": "homogeneous", "sigma_t": _rgb(m["sigma_t"] / scale), "albedo": _rgb(m["albedo"]),
                     "scale": scale, "phase": phase}

    sensor = {"type": "perspective", "fov_axis": "x", "fov": float(cam["fov"]),
              "near_clip": NEAR_CLIP, "far_clip": FAR_CLIP,
              "to_world": T().look_at(origin=cam["origin"].tolist(), target=cam["target"].tolist(),
                                      up=cam["up"].tolist()),
              "film": {"type": "hdrfilm", "width": cam["width"], "height": cam["height"],
                       "pixel_format": "rgb", "component_format": "float32", "rfilter": {"type": "box"}},
              "sampler": {"type": "independent", "sample_count": int(spp), "seed": int(seed)}}
    cm = innermost_medium(media, cam["origin"])
    if cm is not None:
        sensor["medium"] = ref(cm)
    d["sensor"] = sensor

    for i, m in enumerate(media):
        sh = _mi_shape_geometry(m["shape"], sphere_mode)
        sh["bsdf"] = {"type": "null"}
        sh["interior"] = ref(i)
        lo, hi = shape_bounds(m["shape"])
        parent = innermost_medium(media, 0.5 * (lo + hi), exclude=i)
        # The parent must contain this whole medium, not just its centre.
        if parent is not None and _volume(media[parent]["shape"]) <= _volume(m["shape"]):
            parent = None
        if parent is not None:
            sh["exterior"] = ref(parent)
        d[f"boundary_{i}"] = sh

    for i, s in enumerate(scene["shapes"]):
        sh = _mi_shape_geometry(s, sphere_mode)
        bsdf = {"type": "diffuse", "reflectance": _rgb(s["albedo"])}
        bsdf = {"type": "twosided", "bsdf": bsdf} if two_sided else bsdf
        sh["bsdf"] = bsdf
        occluder = None
        if np.any(s["emission"] > 0):
            sh["emitter"] = {"type": "area", "radiance": _rgb(s["emission"])}
            if not emitter_bsdf:
                # Mitsuba 3.9's volpath/volpathmis lose about 5 % of the multiply scattered light of
                # an area emitter that has a non-null BSDF (even a black one) when the emitter lies
                # outside the medium. So the emitter only emits (null BSDF: rays pass through it)
                # and a copy just behind it, opposite its emitting side, reflects and occludes.
                sh["bsdf"] = {"type": "null"}
                occluder = emitter_occluder_geometry(s, sphere_mode)
                occluder["bsdf"] = bsdf
        # Mitsuba's volpath changes the current medium only at shapes that declare interior or
        # exterior; at any other surface the path keeps the medium it travels in, which is vrc's
        # rule (media change only at medium boundaries). So by default nothing is declared here;
        # surface_media=True declares the medium around the bounding-box centre on both sides
        # (identical results for shapes lying in one medium, wrong for shapes that straddle one).
        m = _shape_medium(media, s) if surface_media else None
        if m is not None:
            sh["interior"] = ref(m)
            sh["exterior"] = ref(m)
            if occluder is not None:
                occluder["interior"] = ref(m)
                occluder["exterior"] = ref(m)
        d[f"shape_{i}"] = sh
        if occluder is not None:
            d[f"shape_{i}_occluder"] = occluder

    for i, L in enumerate(scene["lights"]):
        t = L["type"]
        if t == "point":
            e = {"type": "point", "position": L["position"].tolist(), "intensity": _rgb(L["intensity"])}
        elif t == "spot":
            p, a = L["position"], L["direction"]
            up = np.array([0.0, 1.0, 0.0]) if abs(a[1]) < 0.9 else np.array([1.0, 0.0, 0.0])
            e = {"type": "spot", "intensity": _rgb(L["intensity"]),
                 "cutoff_angle": float(L["cutoff_angle"]), "beam_width": float(L["beam_width"]),
                 "to_world": T().look_at(origin=p.tolist(), target=(p + a).tolist(), up=up.tolist())}
        elif t == "directional":
            e = {"type": "directional", "direction": L["direction"].tolist(),
                 "irradiance": _rgb(L["irradiance"])}
        elif t == "constant":
            e = {"type": "constant", "radiance": _rgb(L["radiance"])}
        else:
            raise SceneError(f"lights[{i}]: Mitsuba 3 has no '{t}' light (I*max(0,cos)); "
                             "this scene cannot be converted")
        d[f"light_{i}"] = e
    return d


# ---------------------------------------------------------------------------------------------
# vrc scene -> Mitsuba 3 XML file (needs no Mitsuba): the scene vrc's Mitsuba loader reads back
# ---------------------------------------------------------------------------------------------

def _xml_vec(v):
    return ", ".join(repr(float(x)) for x in v)


def _xml_rgb(name, c):
    return f'<rgb name="{name}" value="{_xml_vec(c)}"/>'


def _xml_matrix(cols, translation):
    m = np.eye(4)
    for j, c in enumerate(cols):
        m[:3, j] = c
    m[:3, 3] = translation
    return '<transform name="to_world"><matrix value="' + " ".join(repr(float(x)) for x in m.reshape(-1)) + '"/></transform>'


def _xml_shape_geometry(s, out_dir):
    t = s["type"]
    if t == "rectangle":
        n = _normalize(np.cross(s["u"], s["v"]))
        return '<shape type="rectangle">' + _xml_matrix([s["u"], s["v"], n], s["center"])
    if t == "box":
        c, h = 0.5 * (s["min"] + s["max"]), 0.5 * (s["max"] - s["min"])
        return (f'<shape type="cube"><transform name="to_world"><scale value="{_xml_vec(h)}"/>'
                f'<translate value="{_xml_vec(c)}"/></transform>')
    if t == "sphere":
        if s.get("segments", 48) != 48:
            raise SceneError("a sphere with segments != 48 has no Mitsuba XML form vrc reads back the same")
        return (f'<shape type="sphere"><point name="center" value="{_xml_vec(s["center"])}"/>'
                f'<float name="radius" value="{float(s["radius"])!r}"/>')
    sc = np.asarray(s["scale"], dtype=np.float64) * np.ones(3)
    return (f'<shape type="obj"><string name="filename" value="{os.path.relpath(s["file"], out_dir)}"/>'
            '<boolean name="face_normals" value="true"/>'
            f'<transform name="to_world"><scale value="{_xml_vec(sc)}"/><translate value="{_xml_vec(s["translate"])}"/>'
            '</transform>')


def _write_vol(path, data):
    """A .vol file (version 3, float32) of data shaped (z, y, x) or (z, y, x, channels)."""
    data = np.asarray(data, dtype="<f4")
    if data.ndim == 3:
        data = data[..., None]
    nz, ny, nx, ch = data.shape
    with open(path, "wb") as f:
        f.write(b"VOL" + bytes([3]))
        f.write(np.array([1, nx, ny, nz, ch], dtype="<i4").tobytes())
        f.write(np.array([0, 0, 0, 1, 1, 1], dtype="<f4").tobytes())
        f.write(data.tobytes())


def to_mitsuba_xml(scene, out_path, max_depth=-1):
    """Writes a parsed vrc scene (parse_vrc_scene) as a Mitsuba 3 XML file (grids as .vol files next
    to it) that Mitsuba renders and that vrc's loader reads back into the same scene: the mapping of
    to_mitsuba_dict with the diffuse BSDF on emitters (emitter_bsdf=True, which vrc's opaque
    emitters are), shapes in the JSON loader's order (surfaces, then media boundaries)."""
    cam, media = scene["camera"], scene["media"]
    out_dir = os.path.dirname(os.path.abspath(out_path))
    stem = os.path.splitext(os.path.basename(out_path))[0]
    L = ['<scene version="3.0.0">',
         f'  <integrator type="volpath"><integer name="max_depth" value="{int(max_depth)}"/></integrator>']
    for i, m in enumerate(media):
        phase = '<phase type="isotropic"/>' if m["g"] == 0 else f'<phase type="hg"><float name="g" value="{float(m["g"])!r}"/></phase>'
        albedo = _xml_rgb("albedo", m["albedo"])
        if m["type"] == "heterogeneous":
            g = m["grid"]
            st = m["sigma_t"]
            grey = bool(np.all(st == st[0]))
            data = g["data"] * st[0] if grey else g["data"][..., None] * st[None, None, None, :]
            scale = max(float(data.max()), 1e-30)
            vol = f"{stem}_medium_{i}.vol"
            _write_vol(os.path.join(out_dir, vol), data / scale)
            lo, hi = g["lo"], g["hi"]
            L.append(f'  <medium type="heterogeneous" id="medium_{i}">{albedo}<float name="scale" value="{scale!r}"/>{phase}'
                     f'<volume type="gridvolume" name="sigma_t"><string name="filename" value="{vol}"/>'
                     f'<transform name="to_world"><scale value="{_xml_vec(hi - lo)}"/><translate value="{_xml_vec(lo)}"/>'
                     '</transform></volume></medium>')
        else:
            scale = max(1.0, float(np.max(m["sigma_t"])))
            L.append(f'  <medium type="homogeneous" id="medium_{i}">{_xml_rgb("sigma_t", m["sigma_t"] / scale)}{albedo}'
                     f'<float name="scale" value="{scale!r}"/>{phase}</medium>')
    sensor_medium = innermost_medium(media, cam["origin"])
    L.append('  <sensor type="perspective"><string name="fov_axis" value="x"/>'
             f'<float name="fov" value="{float(cam["fov"])!r}"/>'
             f'<float name="near_clip" value="{NEAR_CLIP!r}"/><float name="far_clip" value="{FAR_CLIP!r}"/>'
             f'<transform name="to_world"><lookat origin="{_xml_vec(cam["origin"])}" target="{_xml_vec(cam["target"])}" '
             f'up="{_xml_vec(cam["up"])}"/></transform>'
             + ('' if sensor_medium is None else f'<ref name="medium" id="medium_{sensor_medium}"/>') +
             f'<film type="hdrfilm"><integer name="width" value="{cam["width"]}"/><integer name="height" value="{cam["height"]}"/>'
             '<string name="pixel_format" value="rgb"/><string name="component_format" value="float32"/>'
             '<rfilter type="box"/></film></sensor>')
    for s in scene["shapes"]:
        x = _xml_shape_geometry(s, out_dir)
        x += f'<bsdf type="twosided"><bsdf type="diffuse">{_xml_rgb("reflectance", s["albedo"])}</bsdf></bsdf>'
        if np.any(s["emission"] > 0):
            x += f'<emitter type="area">{_xml_rgb("radiance", s["emission"])}</emitter>'
        L.append("  " + x + "</shape>")
    for i, m in enumerate(media):
        x = _xml_shape_geometry(m["shape"], out_dir) + f'<bsdf type="null"/><ref name="interior" id="medium_{i}"/>'
        lo, hi = shape_bounds(m["shape"])
        parent = innermost_medium(media, 0.5 * (lo + hi), exclude=i)
        if parent is not None and _volume(media[parent]["shape"]) > _volume(m["shape"]):
            x += f'<ref name="exterior" id="medium_{parent}"/>'
        L.append("  " + x + "</shape>")
    for i, l in enumerate(scene["lights"]):
        t = l["type"]
        if t == "point":
            L.append(f'  <emitter type="point"><point name="position" value="{_xml_vec(l["position"])}"/>'
                     f'{_xml_rgb("intensity", l["intensity"])}</emitter>')
        elif t == "spot":
            p, a = l["position"], l["direction"]
            up = np.array([0.0, 1.0, 0.0]) if abs(a[1]) < 0.9 else np.array([1.0, 0.0, 0.0])
            L.append(f'  <emitter type="spot"><transform name="to_world"><lookat origin="{_xml_vec(p)}" '
                     f'target="{_xml_vec(p + a)}" up="{_xml_vec(up)}"/></transform>{_xml_rgb("intensity", l["intensity"])}'
                     f'<float name="cutoff_angle" value="{float(l["cutoff_angle"])!r}"/>'
                     f'<float name="beam_width" value="{float(l["beam_width"])!r}"/></emitter>')
        elif t == "directional":
            L.append(f'  <emitter type="directional"><vector name="direction" value="{_xml_vec(l["direction"])}"/>'
                     f'{_xml_rgb("irradiance", l["irradiance"])}</emitter>')
        elif t == "constant":
            L.append(f'  <emitter type="constant">{_xml_rgb("radiance", l["radiance"])}</emitter>')
        else:
            raise SceneError(f"lights[{i}]: Mitsuba 3 has no '{t}' light (I*max(0,cos)); this scene cannot be converted")
    L.append("</scene>")
    with open(out_path, "w") as f:
        f.write("\n".join(L) + "\n")
    return out_path


# ---------------------------------------------------------------------------------------------
# Rendering
# ---------------------------------------------------------------------------------------------

def load_mitsuba_scene(vrc_path_or_scene, **kw):
    mi = _mitsuba()
    scene = load_vrc_scene(vrc_path_or_scene) if isinstance(vrc_path_or_scene, str) else vrc_path_or_scene
    return mi.load_dict(to_mitsuba_dict(scene, **kw)), scene


def render_passes(mi_scene, spp, seeds, pass_spp=None):
    """Average of mi.render over several passes, one per seed, spp/len(seeds) each.
    Returns float64 numpy (H, W, 3), row 0 = top of the image."""
    mi = _mitsuba()
    sensor = mi_scene.sensors()[0]
    w, h = sensor.film().crop_size()
    n = len(seeds)
    if spp % n:
        raise ValueError("spp must be a multiple of the number of passes")
    per = spp // n
    acc = np.zeros((h, w, 3))
    for s in seeds:
        img = mi.render(mi_scene, seed=int(s), spp=per)
        acc += np.array(img, dtype=np.float64)[:, :, :3]
    return acc / n


def default_pass_count(width, height, spp):
    n = 1
    while width * height * spp // n > MAX_PATHS_PER_PASS or spp % n:
        n *= 2
        if n > spp:
            return spp
    return n


def render_vrc_scene(path_or_scene, spp, seed=0, variant=DEFAULT_VARIANT, max_depth=-1, rr_depth=5,
                     two_sided=True, passes=None, sphere_mode="analytic", surface_media=False,
                     emitter_bsdf=False):
    """Renders a vrc scene with Mitsuba; returns numpy float64 (H, W, 3). Pass k uses seed
    seed + k (k = 0 .. passes-1)."""
    setup_mitsuba(variant)
    sc, scene = load_mitsuba_scene(path_or_scene, spp=1, max_depth=max_depth, rr_depth=rr_depth,
                                   two_sided=two_sided, seed=seed, sphere_mode=sphere_mode,
                                   surface_media=surface_media, emitter_bsdf=emitter_bsdf)
    w, h = scene["camera"]["width"], scene["camera"]["height"]
    if passes is None:
        passes = default_pass_count(w, h, spp)
    return render_passes(sc, spp, [seed + k for k in range(passes)])


def write_exr(path, img):
    """Float32 RGB EXR (channels R, G, B) through Mitsuba's Bitmap."""
    mi = _mitsuba()
    arr = np.ascontiguousarray(np.asarray(img, dtype=np.float32)[:, :, :3])
    bmp = mi.Bitmap(arr, pixel_format=mi.Bitmap.PixelFormat.RGB)
    bmp.write(path)


def read_exr(path):
    mi = _mitsuba()
    return np.array(mi.Bitmap(path), dtype=np.float64)


# ---------------------------------------------------------------------------------------------
# Convention checks (numerical; results are quoted in tests/data/README.md)
# ---------------------------------------------------------------------------------------------

def _f(x):
    return [float(a) for a in x]


def verify_conventions(variant=DEFAULT_VARIANT):
    """Checks, on the installed Mitsuba, every convention the converter relies on. Returns a list
    of (name, ok, detail) and prints it."""
    mi = setup_mitsuba(variant)
    T = mi.ScalarTransform4f
    results = []
    # Every loaded object is kept alive until the end: dropping a scene while one of its emitters
    # is still referenced crashes Mitsuba 3.9.1 (llvm) in a later render.
    keep = []

    def load(d):
        obj = mi.load_dict(d)
        keep.append(obj)
        return obj

    def check(name, ok, detail):
        results.append((name, bool(ok), detail))
        print(f"[{'ok' if ok else 'FAIL'}] {name}: {detail}")

    def first(x):
        a = np.array(x, dtype=np.float64).reshape(-1)
        return float(a[0])

    def vec(x):
        return np.array([first(x.x), first(x.y), first(x.z)])

    # 1. Rectangle: local [-1,1]^2, z = 0, normal +z -> with our to_world the normal is u x v.
    u, v, c = np.array([0.5, 0.0, 0.0]), np.array([0.0, 0.0, -0.25]), np.array([0.1, 0.2, 0.3])
    rect = {"type": "rectangle", "center": c, "u": u, "v": v}
    sc = load({"type": "scene", "r": dict(_mi_shape_geometry(rect),
                                                  emitter={"type": "area", "radiance": 1.0})})
    n_expect = _normalize(np.cross(u, v))  # = (0, 1, 0)
    ray = mi.Ray3f(o=mi.Point3f(*_f(c + 2 * n_expect + 0.1 * u)), d=mi.Vector3f(*_f(-n_expect)))
    si = sc.ray_intersect(ray)
    n_geo = vec(si.n)
    p_hit = vec(si.p)
    check("rectangle normal = normalize(u x v)", np.allclose(n_geo, n_expect, atol=1e-5),
          f"ray from the u x v side hits at {p_hit.round(4)}, si.n = {n_geo.round(4)}, expected {n_expect}")
    # Extent: a ray at center + 0.99 u + 0.99 v hits, one at 1.01 u misses.
    hits = []
    for a, b in ((0.99, 0.99), (-0.99, -0.99), (1.01, 0.0), (0.0, 1.01)):
        r = mi.Ray3f(o=mi.Point3f(*_f(c + a * u + b * v + n_expect)), d=mi.Vector3f(*_f(-n_expect)))
        hits.append(bool(np.array(sc.ray_test(r)).reshape(-1)[0]))
    check("rectangle corners = center +- u +- v", hits == [True, True, False, False],
          f"hit at (+.99u,+.99v),(-.99u,-.99v),(1.01u,0),(0,1.01v) = {hits}")
    # One-sided area emitter: emits only on the normal side.
    em = sc.emitters()[0]
    vals = []
    for side in (1.0, -1.0):
        it = mi.Interaction3f()
        it.p = mi.Point3f(*_f(c + side * n_expect))
        it.n = mi.Normal3f(0.0, 0.0, 0.0)
        ds, val = em.sample_direction(it, mi.Point2f(0.5, 0.5))
        vals.append(first(val[0]))
    check("area emitter is one-sided (front = u x v)", vals[0] > 0 and vals[1] == 0,
          f"NEE weight from front {vals[0]:.4f}, from back {vals[1]:.4f}")

    # 2. Cube: [-1,1]^3 with outward normals.
    sc = load({"type": "scene", "b": _mi_shape_geometry(
        {"type": "box", "min": np.array([1.0, 2.0, 3.0]), "max": np.array([2.0, 4.0, 7.0])})})
    si = sc.ray_intersect(mi.Ray3f(o=mi.Point3f(1.5, 10.0, 5.0), d=mi.Vector3f(0, -1, 0)))
    p_hit = vec(si.p)
    n_geo = vec(si.n)
    check("cube maps to [min,max] with outward normals", np.allclose(p_hit, [1.5, 4.0, 5.0], atol=1e-5) and
          np.allclose(n_geo, [0, 1, 0], atol=1e-5), f"hit {p_hit.round(4)}, n {n_geo.round(4)}")

    # 3. HG sign: Mitsuba's mi.wi points back along the incoming ray (wi = -ray.d).
    ph = load({"type": "hg", "g": 0.7})
    mei = mi.MediumInteraction3f()
    d_in = np.array([0.0, 0.0, 1.0])
    mei.wi = mi.Vector3f(*_f(-d_in))
    mei.sh_frame = mi.Frame3f(mei.wi)
    ctx = mi.PhaseFunctionContext(None)

    def phase_eval(wo):
        r = ph.eval_pdf(ctx, mei, mi.Vector3f(*_f(wo)))
        return first(r[0] if isinstance(r, tuple) else r)

    fwd, back = phase_eval(d_in), phase_eval(-d_in)
    g = 0.7
    hg = lambda cos: (1 - g * g) / (4 * math.pi * (1 + g * g - 2 * g * cos) ** 1.5)
    check("hg g>0 scatters forward (continues along ray.d)", fwd > back and abs(fwd - hg(1)) < 1e-3 * hg(1)
          and abs(back - hg(-1)) < 1e-3 * hg(-1),
          f"p(forward) = {fwd:.5f} (HG(cos=1) = {hg(1):.5f}), p(backward) = {back:.5f} (HG(cos=-1) = {hg(-1):.5f})")

    # 4. Spot: axis = local +z of to_world (look_at position -> position + direction);
    #    falloff 1 inside beam_width, (cutoff - theta)/(cutoff - beam) in angle, 0 beyond cutoff.
    pos, axis = np.array([0.0, 3.0, 0.0]), np.array([0.0, -1.0, 0.0])
    cutoff, beam = 30.0, 10.0
    sp = load({"type": "spot", "intensity": 1.0, "cutoff_angle": cutoff, "beam_width": beam,
                       "to_world": T().look_at(origin=pos.tolist(), target=(pos + axis).tolist(),
                                               up=[1, 0, 0])})
    worst = 0.0
    rows = []
    for th in (0.0, 5.0, 12.0, 15.0, 20.0, 25.0, 29.0, 31.0):
        t = math.radians(th)
        dist = 2.0
        p = pos + dist * np.array([math.sin(t), -math.cos(t), 0.0])
        it = mi.Interaction3f()
        it.p = mi.Point3f(*_f(p))
        ds, val = sp.sample_direction(it, mi.Point2f(0.5, 0.5))
        got = first(val[0]) * dist * dist
        lin = 1.0 if th <= beam else max(0.0, (cutoff - th) / (cutoff - beam))
        worst = max(worst, abs(got - lin))
        rows.append(f"{th:g}deg:{got:.4f}/{lin:.4f}")
    # The opposite direction must be dark.
    it = mi.Interaction3f()
    it.p = mi.Point3f(*_f(pos - 2 * axis))
    _, val = sp.sample_direction(it, mi.Point2f(0.5, 0.5))
    back_val = first(val[0])
    check("spot axis and linear-in-angle falloff", worst < 2e-3 and back_val == 0,
          "I*d^2 measured/expected " + " ".join(rows) + f"; behind: {back_val}")

    # 5. Directional: 'direction' is the direction light travels; 'irradiance' W/m^2.
    dl = load({"type": "directional", "direction": [0.0, -1.0, 0.0], "irradiance": 2.5})
    sc = load({"type": "scene", "e": dl, "s": {"type": "sphere", "radius": 1.0,
                                                         "bsdf": {"type": "null"}}})
    dl = sc.emitters()[0]
    it = mi.Interaction3f()
    it.p = mi.Point3f(0.0, 0.0, 0.0)
    ds, val = dl.sample_direction(it, mi.Point2f(0.5, 0.5))
    d_to = vec(ds.d)
    check("directional: 'direction' = travel direction, value = irradiance",
          np.allclose(d_to, [0, 1, 0], atol=1e-6) and abs(first(val[0]) - 2.5) < 1e-5,
          f"direction toward the light {d_to}, irradiance {first(val[0]):.4f}")

    # 6. Camera: fov_axis x is the horizontal fov; film (0,0) = top-left seen from the camera
    #    (left = camera's left, top = up).
    cam = {"origin": np.array([0.0, 0.0, 0.0]), "target": np.array([0.0, 0.0, -1.0]),
           "up": np.array([0.0, 1.0, 0.0]), "fov": 60.0, "width": 32, "height": 16}
    sens = load({"type": "perspective", "fov_axis": "x", "fov": cam["fov"], "near_clip": NEAR_CLIP,
                         "to_world": T().look_at(origin=[0, 0, 0], target=[0, 0, -1], up=[0, 1, 0]),
                         "film": {"type": "hdrfilm", "width": 32, "height": 16, "rfilter": {"type": "box"}}})

    def cam_dir(x, y):
        r, _ = sens.sample_ray(0.0, 0.5, mi.Point2f(x, y), mi.Point2f(0.5, 0.5))
        return vec(r.d)

    dl_, dr_ = cam_dir(0.0, 0.5), cam_dir(1.0, 0.5)
    dt_, db_ = cam_dir(0.5, 0.0), cam_dir(0.5, 1.0)
    hfov = math.degrees(math.acos(np.clip(np.dot(dl_, dr_), -1, 1)))
    vfov = math.degrees(math.acos(np.clip(np.dot(dt_, db_), -1, 1)))
    vfov_expect = 2 * math.degrees(math.atan(math.tan(math.radians(30)) * 16 / 32))
    check("fov_axis x = horizontal fov", abs(hfov - 60) < 1e-3 and abs(vfov - vfov_expect) < 1e-3,
          f"angle film-left..film-right = {hfov:.4f} deg, top..bottom = {vfov:.4f} (expected {vfov_expect:.4f})")
    check("film x=0 is the camera's left, y=0 is up", dl_[0] < 0 and dt_[1] > 0,
          f"looking down -z with up +y: film(0,.5) dir {dl_.round(3)}, film(.5,0) dir {dt_.round(3)}")
    # Render check: image array row 0 = top, column 0 = camera's left.
    scene = {"camera": cam, "media": [], "lights": [], "shapes": [
        {"type": "rectangle", "center": np.array([-0.5, 0.0, -2.0]), "u": np.array([0.1, 0, 0]),
         "v": np.array([0, 0.1, 0]), "albedo": np.zeros(3), "emission": np.array([1.0, 0, 0])},
        {"type": "rectangle", "center": np.array([0.0, 0.5, -2.0]), "u": np.array([0.1, 0, 0]),
         "v": np.array([0, 0.1, 0]), "albedo": np.zeros(3), "emission": np.array([0, 1.0, 0])}]}
    img = np.array(mi.render(load(to_mitsuba_dict(scene, spp=16)), spp=16))
    ry, rx = np.unravel_index(np.argmax(img[:, :, 0]), img.shape[:2])
    gy, gx = np.unravel_index(np.argmax(img[:, :, 1]), img.shape[:2])
    check("rendered array: row 0 = top, column 0 = camera's left",
          rx < 16 and abs(ry - 7.5) < 2 and gy < 8 and abs(gx - 15.5) < 2,
          f"red square at world left (-x) lands at column {rx} (of 32), green square above (+y) at row {gy} (of 16)")

    # 7. Emissive shape with an albedo: hit radiance = emission + reflection (the emitter has a null
    #    BSDF; the reflection comes from its occluder copy, occluder_offset behind it).
    I, dist = 4.0, 1.0
    scene = {"camera": {"origin": np.array([0, 0, 3.0]), "target": np.zeros(3), "up": np.array([0, 1.0, 0]),
                        "fov": 0.2, "width": 2, "height": 2},
             "media": [], "lights": [{"type": "point", "position": np.array([0, 0, dist]),
                                      "intensity": np.array([I] * 3)}],
             "shapes": [{"type": "rectangle", "center": np.zeros(3), "u": np.array([1.0, 0, 0]),
                         "v": np.array([0, 1.0, 0]), "albedo": np.array([0.5] * 3),
                         "emission": np.array([0.2] * 3)}]}
    # (volpath picks one of the two emitters per NEE sample: noisy, hence many samples.)
    img = np.array(mi.render(load(to_mitsuba_dict(scene, spp=16384)), spp=16384))
    dlt = occluder_offset(scene["shapes"][0])
    expect = 0.2 + 0.5 / math.pi * I / (dist + dlt) ** 2  # nothing else in the scene to bounce from
    got = float(img[:, :, 0].mean())
    check("emissive shape also reflects with its albedo (albedo/pi)", abs(got - expect) < 0.01 * expect,
          f"pixel {got:.4f}, emission + albedo/pi * I/(d + {dlt:.2e})^2 = {expect:.4f} (emission alone 0.2)")

    # 8. Box filter + independent sampler: a half-covered pixel averages to ~0.5.
    scene = {"camera": {"origin": np.array([0, 0, 1.0]), "target": np.zeros(3), "up": np.array([0, 1.0, 0]),
                        "fov": 90.0, "width": 2, "height": 2}, "media": [], "lights": [],
             "shapes": [{"type": "rectangle", "center": np.array([0.5, 0, 0]), "u": np.array([0.5, 0, 0]),
                         "v": np.array([0, 2.0, 0]), "albedo": np.zeros(3), "emission": np.ones(3)}]}
    img = np.array(mi.render(load(to_mitsuba_dict(scene, spp=4096)), spp=4096))[:, :, 0]
    check("box filter: pixels [0,1)x[0,1), camera-right half lit", np.allclose(img[:, 1], 1, atol=1e-3) and
          np.allclose(img[:, 0], 0, atol=1e-3), f"image {img.round(3).tolist()}")
    # A pixel cut by an edge in its middle -> 0.5 (no filter wider than the pixel).
    scene["camera"]["width"] = 3
    scene["camera"]["height"] = 1
    img = np.array(mi.render(load(to_mitsuba_dict(scene, spp=4096)), spp=4096))[0, :, 0]
    check("box filter has no footprint outside the pixel", abs(img[1] - 0.5) < 0.03 and img[0] < 1e-3 and
          img[2] > 0.999, f"3x1 image with an edge through the middle pixel: {img.round(3).tolist()}")

    # 9. Camera in a medium: transmittance of the camera ray starts at the eye (near_clip small).
    sig = 0.7
    scene = {"camera": {"origin": np.zeros(3), "target": np.array([0, 0, -1.0]), "up": np.array([0, 1.0, 0]),
                        "fov": 2.0, "width": 1, "height": 1},
             "media": [{"sigma_t": np.array([sig] * 3), "albedo": np.zeros(3), "g": 0.0,
                        "shape": {"type": "box", "min": np.array([-5, -5, -5.0]), "max": np.array([5, 5, 5.0])}}],
             "lights": [],
             "shapes": [{"type": "rectangle", "center": np.array([0, 0, -2.0]), "u": np.array([1.0, 0, 0]),
                         "v": np.array([0, 1.0, 0]), "albedo": np.zeros(3), "emission": np.ones(3)}]}
    md = to_mitsuba_dict(scene, spp=65536)  # free-flight sampling: a Bernoulli estimate, noisy
    img = np.array(mi.render(load(md), spp=65536))
    got = float(img.mean())
    check("camera inside a medium: sensor medium set, L = exp(-sigma_t d)", "medium" in md["sensor"] and
          abs(got - math.exp(-2 * sig)) < 0.02 * math.exp(-2 * sig),
          f"absorbing fog sigma_t {sig}, emitter at 2 m: {got:.4f} vs exp(-1.4) = {math.exp(-1.4):.4f}")

    # 10. Back faces: Mitsuba's plain diffuse is black seen from behind; "twosided" reflects.
    scene = {"camera": {"origin": np.array([0, 0, 3.0]), "target": np.zeros(3), "up": np.array([0, 1.0, 0]),
                        "fov": 0.2, "width": 2, "height": 2}, "media": [],
             "lights": [{"type": "point", "position": np.array([0, 0, 1.0]), "intensity": np.array([4.0] * 3)}],
             "shapes": [{"type": "rectangle", "center": np.zeros(3), "u": np.array([0, 1.0, 0]),
                         "v": np.array([1.0, 0, 0]), "albedo": np.array([0.5] * 3), "emission": np.zeros(3)}]}
    one = float(np.array(mi.render(load(to_mitsuba_dict(scene, spp=16, two_sided=False)), spp=16)).mean())
    two = float(np.array(mi.render(load(to_mitsuba_dict(scene, spp=16, two_sided=True)), spp=16)).mean())
    expect = 0.5 / math.pi * 4.0
    check("back face: diffuse black, twosided = albedo/pi", one == 0 and abs(two - expect) < 1e-3 * expect,
          f"rectangle facing away (u x v = -z), lit and seen from +z: diffuse {one:.4f}, "
          f"twosided {two:.4f} (albedo/pi * I/d^2 = {expect:.4f})")

    # 11. OBJ: translate/scale transform, counter-clockwise front, point-in-mesh parity.
    import tempfile
    with tempfile.TemporaryDirectory() as tmp:
        objp = os.path.join(tmp, "tri.obj")
        with open(objp, "w") as f:  # a unit quad (two CCW triangles seen from +z) and a tetrahedron
            f.write("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n")
        s = _parse_shape({"type": "obj", "file": objp, "translate": [1, 2, 3], "scale": [2, 3, 1]},
                         "obj", tmp, True)
        sc = load({"type": "scene", "o": _mi_shape_geometry(s)})
        si = sc.ray_intersect(mi.Ray3f(o=mi.Point3f(2.5, 4.0, 10.0), d=mi.Vector3f(0, 0, -1)))
        p_hit, n_geo = vec(si.p), vec(si.n)
        miss = bool(np.array(sc.ray_test(mi.Ray3f(o=mi.Point3f(3.5, 4.0, 10.0), d=mi.Vector3f(0, 0, -1)))).reshape(-1)[0])
        check("obj: p*scale + translate, CCW front", np.allclose(p_hit, [2.5, 4.0, 3.0], atol=1e-5) and
              np.allclose(n_geo, [0, 0, 1], atol=1e-5) and not miss,
              f"quad [0,1]^2 scaled (2,3,1), moved (1,2,3): hit {p_hit.round(4)}, n {n_geo.round(4)}, "
              f"x=3.5 misses: {not miss}")
        tetp = os.path.join(tmp, "tet.obj")
        with open(tetp, "w") as f:
            f.write("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n")
        s = _parse_shape({"type": "obj", "file": tetp}, "obj", tmp, True)
        ins = [point_inside(s, np.array(p)) for p in ([0.1, 0.1, 0.1], [0.3, 0.3, 0.3], [0.2, 0.2, 0.7])]
        check("point-in-obj by ray parity", ins == [True, True, False], f"tetrahedron: {ins}")

    # 12. vrc's sphere tessellation (--sphere-mesh): outward CCW normals; size vs the true sphere.
    v, f = vrc_sphere_mesh([0.0, 0.0, 0.0], 1.0, 48)
    e1, e2 = v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]]
    cr = np.cross(e1, e2)
    centroid = v[f].mean(1)
    outward = bool(np.all(np.einsum("ij,ij->i", cr, centroid) > 0))
    area = 0.5 * np.linalg.norm(cr, axis=1).sum()
    vol = np.einsum("ij,ij->i", v[f[:, 0]], np.cross(v[f[:, 1]], v[f[:, 2]])).sum() / 6
    sc = load({"type": "scene", "s": _mi_shape_geometry({"type": "sphere", "center": np.zeros(3), "radius": 1.0,
                                                          "segments": 48}, "mesh")})
    si = sc.ray_intersect(mi.Ray3f(o=mi.Point3f(0.3, 0.2, 5.0), d=mi.Vector3f(0, 0, -1)))
    n_geo, p_hit = vec(si.n), vec(si.p)
    check("vrc sphere mesh: outward, area and volume vs analytic", outward and np.dot(n_geo, p_hit) > 0.9,
          f"{len(f)} triangles, all CCW outward: {outward}; area/(4 pi r^2) = {area / (4 * math.pi):.5f}, "
          f"volume/(4/3 pi r^3) = {vol / (4 * math.pi / 3):.5f}, equator silhouette radius "
          f"cos(pi/48) = {math.cos(math.pi / 48):.5f} r")

    # 13. A surface inside a medium with no declared media: the path keeps the medium after the
    #     bounce (NEE from the surface is attenuated) - the same as declaring the medium.
    sig, rho, I = 0.5, 0.5, 4.0
    scene = {"camera": {"origin": np.array([0, 0, 3.0]), "target": np.zeros(3), "up": np.array([0, 1.0, 0]),
                        "fov": 0.2, "width": 1, "height": 1},
             "media": [{"sigma_t": np.array([sig] * 3), "albedo": np.zeros(3), "g": 0.0,
                        "shape": {"type": "box", "min": np.array([-5, -5, -5.0]), "max": np.array([5, 5, 5.0])}}],
             "lights": [{"type": "point", "position": np.array([0, 0, 1.0]), "intensity": np.array([I] * 3)}],
             "shapes": [{"type": "rectangle", "center": np.zeros(3), "u": np.array([1.0, 0, 0]),
                         "v": np.array([0, 1.0, 0]), "albedo": np.array([rho] * 3), "emission": np.zeros(3)}]}
    expect = math.exp(-3 * sig) * rho / math.pi * I * math.exp(-1 * sig)
    got = {}
    for mode in (False, True):
        got[mode] = float(np.array(mi.render(load(to_mitsuba_dict(scene, spp=65536, surface_media=mode)),
                                             spp=65536)).mean())
    check("surface in a medium keeps the path's medium", all(abs(g - expect) < 0.02 * expect for g in got.values()),
          f"absorbing fog, camera 3 m and point light 1 m from a diffuse plane: undeclared {got[False]:.4f}, "
          f"declared {got[True]:.4f}, expected exp(-4 sigma) rho/pi I = {expect:.4f} "
          f"(light path in vacuum would give {expect * math.exp(sig):.4f})")

    # 14. Nested media: the inner boundary's exterior is the outer medium.
    s1, s2 = 0.3, 1.0
    scene = {"camera": {"origin": np.array([0, 0, 5.0]), "target": np.zeros(3), "up": np.array([0, 1.0, 0]),
                        "fov": 0.2, "width": 1, "height": 1}, "lights": [],
             "media": [{"sigma_t": np.array([s1] * 3), "albedo": np.zeros(3), "g": 0.0,
                        "shape": {"type": "box", "min": np.array([-2, -2, -2.0]), "max": np.array([2, 2, 2.0])}},
                       {"sigma_t": np.array([s2] * 3), "albedo": np.zeros(3), "g": 0.0,
                        "shape": {"type": "sphere", "center": np.zeros(3), "radius": 0.5}}],
             "shapes": [{"type": "rectangle", "center": np.array([0, 0, -3.0]), "u": np.array([1.0, 0, 0]),
                         "v": np.array([0, 1.0, 0]), "albedo": np.zeros(3), "emission": np.ones(3)}]}
    md = to_mitsuba_dict(scene, spp=65536)
    got = float(np.array(mi.render(load(md), spp=65536)).mean())
    expect = math.exp(-s1 * 3.0 - s2 * 1.0)
    check("nested media: inner boundary exterior = outer medium",
          md["boundary_1"].get("exterior", {}).get("id") == "medium_0" and "exterior" not in md["boundary_0"]
          and abs(got - expect) < 0.03 * expect,
          f"absorbing box (sigma {s1}, 4 m) around a sphere (sigma {s2}, 1 m): {got:.4f} vs "
          f"exp(-{s1}*3 - {s2}*1) = {expect:.4f}")

    # 15. An emitter (null BSDF) still casts a shadow, through its occluder copy just behind it.
    I = 4.0
    scene = {"camera": {"origin": np.array([0, 0, 3.0]), "target": np.zeros(3), "up": np.array([0, 1.0, 0]),
                        "fov": 0.2, "width": 2, "height": 2}, "media": [],
             "lights": [{"type": "point", "position": np.array([2.0, 0, 1.0]), "intensity": np.array([I] * 3)}],
             "shapes": [{"type": "rectangle", "center": np.zeros(3), "u": np.array([0.2, 0, 0]),
                         "v": np.array([0, 0.2, 0]), "albedo": np.array([0.5] * 3), "emission": np.zeros(3)},
                        {"type": "rectangle", "center": np.array([1.0, 0, 0.5]), "u": np.array([0.3, 0, 0]),
                         "v": np.array([0, 0.3, 0]), "albedo": np.array([0.5] * 3),
                         "emission": np.array([0.2] * 3)}]}
    md = to_mitsuba_dict(scene, spp=1024)
    got = float(np.array(mi.render(load(md), spp=1024)).mean())
    del md["shape_1_occluder"]
    bare = float(np.array(mi.render(load(md), spp=1024)).mean())
    unblocked = 0.5 / math.pi * I * (1 / math.sqrt(5)) / 5
    check("emitter = null BSDF + occluder copy behind it: still casts its shadow", got < 1e-6 and
          abs(bare - unblocked) < 0.02 * unblocked,
          f"plane behind an emitting panel (emitting away from it) as seen from a point light: {got:.2e}; "
          f"without the occluder copy {bare:.4f} (unshadowed albedo/pi * I cos/d^2 = {unblocked:.4f})")
    return results


# ---------------------------------------------------------------------------------------------
# CLI
# ---------------------------------------------------------------------------------------------

def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("scene", nargs="?", help="vrc scene JSON")
    ap.add_argument("-o", "--output", help="output EXR (default: print the mean RGB only)")
    ap.add_argument("--spp", type=int, default=256)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--passes", type=int, default=None, help="split spp into this many mi.render calls")
    ap.add_argument("--variant", default=DEFAULT_VARIANT)
    ap.add_argument("--scalar", action="store_true", help=f"use {FALLBACK_VARIANT} (slow, no LLVM needed)")
    ap.add_argument("--max-depth", type=int, default=-1)
    ap.add_argument("--rr-depth", type=int, default=5)
    ap.add_argument("--one-sided-bsdf", action="store_true",
                    help="plain diffuse (back faces black in Mitsuba) instead of twosided")
    ap.add_argument("--assign-surface-media", action="store_true",
                    help="declare interior/exterior media on surfaces too (default: Mitsuba keeps the "
                         "path's medium at surfaces, like vrc)")
    ap.add_argument("--sphere-mesh", action="store_true",
                    help="spheres as vrc's tessellated mesh instead of Mitsuba's analytic sphere")
    ap.add_argument("--emitter-bsdf", action="store_true",
                    help="old mapping: the diffuse BSDF on the emitting shape itself instead of a null "
                         "BSDF plus an occluder copy behind it (volpath then loses light; see README)")
    ap.add_argument("--print-dict", action="store_true", help="print the Mitsuba dict and exit")
    ap.add_argument("--xml", metavar="OUT.xml", help="write the scene as a Mitsuba 3 XML file (grids as .vol "
                    "files beside it) and exit; needs no Mitsuba")
    ap.add_argument("--verify-conventions", action="store_true")
    a = ap.parse_args(argv)
    variant = FALLBACK_VARIANT if a.scalar else a.variant
    if a.verify_conventions:
        res = verify_conventions(variant)
        return 0 if all(ok for _, ok, _ in res) else 1
    if not a.scene:
        ap.error("a scene is required")
    try:
        if a.xml:
            to_mitsuba_xml(load_vrc_scene(a.scene), a.xml, max_depth=a.max_depth)
            print(a.xml)
            return 0
        if a.print_dict:
            setup_mitsuba(variant)
            d = to_mitsuba_dict(load_vrc_scene(a.scene), spp=a.spp, max_depth=a.max_depth,
                                rr_depth=a.rr_depth, two_sided=not a.one_sided_bsdf, seed=a.seed,
                                sphere_mode="mesh" if a.sphere_mesh else "analytic",
                                surface_media=a.assign_surface_media, emitter_bsdf=a.emitter_bsdf)
            print(json.dumps(d, indent=2, default=str))
            return 0
        t0 = time.time()
        img = render_vrc_scene(a.scene, a.spp, seed=a.seed, variant=variant, max_depth=a.max_depth,
                               rr_depth=a.rr_depth, two_sided=not a.one_sided_bsdf, passes=a.passes,
                               sphere_mode="mesh" if a.sphere_mesh else "analytic",
                               surface_media=a.assign_surface_media, emitter_bsdf=a.emitter_bsdf)
        dt = time.time() - t0
    except (SceneError, OSError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    if a.output:
        write_exr(a.output, img)
    print(json.dumps({"mean_rgb": [round(float(x), 6) for x in img.reshape(-1, 3).mean(0)],
                      "spp": a.spp, "time_s": round(dt, 3), "variant": variant,
                      "output": a.output}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
