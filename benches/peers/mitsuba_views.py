"""Render every view of a transforms.json of a PLY mesh with Mitsuba 3 from one scene load, as
`lumiere render MESH.ply --cameras transforms.json` does, and print the times as JSON.

    python3 mitsuba_views.py MESH.ply transforms.json --point-light X,Y,Z,R,G,B \
        --spp 4 --threads 2 [--variant llvm_ad_rgb] [--out-dir DIR] \
        [--integrator direct|path --max-depth 6 --rr-depth 100]

The mesh is diffuse (Mitsuba's default reflectance 0.5), lit by one point light, rendered with
Mitsuba's `direct` integrator (one emitter sample, no BSDF sample) or its `path` integrator
(`--max-depth` counts vertices from the camera, so 6 is lumiere's `--max-depth 5`; roulette from
`--rr-depth` on, so a depth beyond the maximum turns it off), the `independent` sampler and a
box filter, one sensor per frame (pinhole: `camera_angle_x` or `fl_x` as the horizontal field of
view; OpenGL camera-to-world matrices, looking down -Z with +Y up). Timed: `load_dict` (the
PLY read and the BVH build) and each `mi.render` with its evaluation (Dr.Jit is lazy).
"""

import argparse
import json
import math
import os
import time


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("mesh")
    ap.add_argument("transforms")
    ap.add_argument("--point-light", required=True, help="X,Y,Z,R,G,B (intensity)")
    ap.add_argument("--variant", default="llvm_ad_rgb")
    ap.add_argument("--spp", type=int, default=4)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--out-dir")
    ap.add_argument("--integrator", choices=["direct", "path"], default="direct")
    ap.add_argument("--max-depth", type=int, default=6)
    ap.add_argument("--rr-depth", type=int, default=5)
    a = ap.parse_args()

    import drjit as dr
    import mitsuba as mi

    mi.set_variant(a.variant)
    dr.set_thread_count(a.threads)
    doc = json.load(open(a.transforms))
    light = [float(v) for v in a.point_light.split(",")]
    scene = {
        "type": "scene",
        "integrator": ({"type": "direct", "emitter_samples": 1, "bsdf_samples": 0}
                       if a.integrator == "direct" else
                       {"type": "path", "max_depth": a.max_depth, "rr_depth": a.rr_depth}),
        "mesh": {"type": "ply", "filename": os.path.abspath(a.mesh),
                 "bsdf": {"type": "diffuse"}},
        "light": {"type": "point", "position": light[:3],
                  "intensity": {"type": "rgb", "value": light[3:]}},
    }
    for i, f in enumerate(doc["frames"]):
        get = lambda k: f.get(k, doc.get(k))  # noqa: E731 (per-frame wins)
        w, h = int(get("w")), int(get("h"))
        fl_x = get("fl_x")
        fov_x = 2 * math.atan(0.5 * w / fl_x) if fl_x else get("camera_angle_x")
        m = f["transform_matrix"]
        eye = [m[0][3], m[1][3], m[2][3]]
        back = [m[0][2], m[1][2], m[2][2]]
        up = [m[0][1], m[1][1], m[2][1]]
        target = [eye[k] - back[k] for k in range(3)]
        scene[f"sensor_{i:04d}"] = {
            "type": "perspective",
            "fov": math.degrees(fov_x),
            "fov_axis": "x",
            "to_world": mi.ScalarTransform4f().look_at(origin=eye, target=target, up=up),
            "sampler": {"type": "independent", "sample_count": a.spp},
            "film": {"type": "hdrfilm", "width": w, "height": h, "rfilter": {"type": "box"}},
        }
    t0 = time.perf_counter()
    s = mi.load_dict(scene)
    load = time.perf_counter() - t0
    renders = []
    for i in range(len(doc["frames"])):
        t0 = time.perf_counter()
        img = mi.render(s, sensor=i, spp=a.spp)
        dr.eval(img)
        dr.sync_thread()
        renders.append(time.perf_counter() - t0)
        if a.out_dir:
            os.makedirs(a.out_dir, exist_ok=True)
            mi.util.write_bitmap(os.path.join(a.out_dir, f"view_{i:04d}.exr"), img,
                                 write_async=False)
    print(json.dumps({"views": len(renders), "load": load, "render_total": sum(renders),
                      "renders": renders}))


if __name__ == "__main__":
    main()
