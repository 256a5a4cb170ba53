"""Build a Mitsuba 3 scene dict from lumiere's own scene files (.toml + .obj + .mtl).

Nothing here is written by hand per scene: the camera (eye, look_at, up, vertical fov, size)
comes from the TOML, the geometry from the OBJ (polygons fan-triangulated, as lumiere's loader
does), diffuse albedos from the MTL's Kd, and area-light radiance from its Ke. Faces are grouped
by material into one Mitsuba mesh each, with face normals (flat shading, as lumiere: the OBJ has
no vn). Lumiere's emitters are one-sided, emitting on the side their winding normal
(p1 - p0) x (p2 - p0) points to; Mitsuba's area emitters emit on the same side.
"""

import os
import sys

try:
    import tomllib
except ImportError:  # Python < 3.11
    import tomli as tomllib


def read_mtl(path):
    mats, cur = {}, None
    with open(path) as f:
        for line in f:
            t = line.split()
            if not t or t[0].startswith("#"):
                continue
            if t[0] == "newmtl":
                cur = t[1]
                mats[cur] = {"Kd": [0.0, 0.0, 0.0], "Ke": [0.0, 0.0, 0.0]}
            elif cur is not None and t[0] in ("Kd", "Ke", "Ks"):
                mats[cur][t[0]] = [float(x) for x in t[1:4]]
    return mats


def read_obj(path):
    """Returns (mtllib or None, {material: [(p0, p1, p2), ...]})."""
    verts, groups, mat, mtllib = [], {}, None, None
    with open(path) as f:
        for line in f:
            t = line.split()
            if not t or t[0].startswith("#"):
                continue
            if t[0] == "v":
                verts.append(tuple(float(x) for x in t[1:4]))
            elif t[0] == "mtllib":
                mtllib = t[1]
            elif t[0] == "usemtl":
                mat = t[1]
            elif t[0] == "f":
                idx = []
                for s in t[1:]:
                    i = int(s.split("/")[0])
                    idx.append(i - 1 if i > 0 else len(verts) + i)
                for k in range(1, len(idx) - 1):
                    groups.setdefault(mat, []).append(
                        (verts[idx[0]], verts[idx[k]], verts[idx[k + 1]])
                    )
    return mtllib, groups


def scene_dict(mi, toml_path, integrator, width=None, height=None, spp=64, sampler="independent"):
    """`integrator` is a Mitsuba integrator dict, e.g. {"type": "direct", ...}; `sampler` the
    name of a Mitsuba sampler plugin."""
    with open(toml_path, "rb") as f:
        cfg = tomllib.load(f)
    base = os.path.dirname(os.path.abspath(toml_path))
    obj_path = os.path.join(base, cfg["obj"])
    mtllib, groups = read_obj(obj_path)
    mats = read_mtl(os.path.join(os.path.dirname(obj_path), mtllib)) if mtllib else {}
    cam = cfg["camera"]
    w = width or cfg.get("render", {}).get("width", 512)
    h = height or cfg.get("render", {}).get("height", 512)
    T = mi.ScalarTransform4f
    scene = {
        "type": "scene",
        "integrator": integrator,
        "sensor": {
            "type": "perspective",
            "fov": float(cam["fov"]),
            "fov_axis": "y",
            "near_clip": 1e-2,
            "far_clip": 1e5,
            "to_world": T().look_at(
                origin=cam["eye"], target=cam["look_at"], up=cam["up"]
            ),
            "film": {
                "type": "hdrfilm",
                "width": w,
                "height": h,
                "rfilter": {"type": "box"},
                "pixel_format": "rgb",
            },
            "sampler": {"type": sampler, "sample_count": spp},
        },
    }
    for name, tris in groups.items():
        m = mats.get(name, {"Kd": [0.5, 0.5, 0.5], "Ke": [0.0, 0.0, 0.0]})
        props = {"bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": m["Kd"]}}}
        if any(m["Ke"]):
            props["emitter"] = {"type": "area", "radiance": {"type": "rgb", "value": m["Ke"]}}
        scene[name] = build_shape(name, tris, props)
    return scene


def build_shape(name, tris, props):
    """A Mitsuba shape for one material's triangles: written as a small temporary OBJ (positions
    only, one vertex per corner) that Mitsuba's loader reads with face normals."""
    import tempfile

    d = tempfile.mkdtemp(prefix="lumiere-mi-")
    path = os.path.join(d, f"{name}.obj")
    with open(path, "w") as f:
        for tri in tris:
            for p in tri:
                f.write(f"v {p[0]!r} {p[1]!r} {p[2]!r}\n")
        for i in range(len(tris)):
            f.write(f"f {3*i+1} {3*i+2} {3*i+3}\n")
    shape = {"type": "obj", "filename": path, "face_normals": True}
    shape.update(props)
    return shape


if __name__ == "__main__":
    import mitsuba as mi

    mi.set_variant("scalar_rgb")
    print(scene_dict(mi, sys.argv[1], {"type": "direct"}))
