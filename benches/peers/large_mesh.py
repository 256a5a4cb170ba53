"""Path tracing of one large mesh, lumiere against Mitsuba 3, render time only, same run.

    python3 benches/peers/large_mesh.py MESH.ply [--size 512] [--spp 16] [--threads 2] \
        [--rounds 3] [--point-light 3,4,5,60,60,60] [--lumiere target/release/lumiere] \
        [--work /tmp/lumiere-large-mesh] [--lumiere-args "--embree-quality=high --embree-compact=off"]

One view of the mesh (lumiere's `--orbit 1`, written untimed as a transforms.json that both
render), diffuse (reflectance 0.5), one point light, path tracing to depth 5 with next-event
estimation and no Russian roulette: lumiere `--direct mis --samples 1 --max-depth 5
--russian-roulette off --embree-robust off`, Mitsuba `path` with `max_depth` 6 (it counts the
camera vertex) and `rr_depth` 100, the `independent` sampler and a box filter. Mitsuba renders
once untimed first (its LLVM kernels compile on first use and are cached on disk).

Timed: the render alone, as each reports it (lumiere's `--stats` `seconds.render`; Mitsuba's
`mi.render` and its evaluation), so that neither program's mesh load and BVH build is in it.
Rounds interleave the two; each round gives the ratio lumiere/Mitsuba of its two times, and the
median of those ratios is the result. The last round's images are compared (`lumiere compare`).
"""

import argparse
import json
import os
import shlex
import statistics
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
LLVM = "/usr/lib/x86_64-linux-gnu/libLLVM.so.19.1"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("mesh")
    ap.add_argument("--size", type=int, default=512)
    ap.add_argument("--spp", type=int, default=16)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--point-light", default="3,4,5,60,60,60")
    ap.add_argument("--lumiere", default="target/release/lumiere")
    ap.add_argument("--work", default="/tmp/lumiere-large-mesh")
    ap.add_argument("--lumiere-args", default="",
                    help="extra arguments for lumiere's timed renders, e.g. the BVH Mitsuba builds: "
                         "'--embree-quality=high --embree-compact=off'")
    a = ap.parse_args()
    env = dict(os.environ, DRJIT_LIBLLVM_PATH=os.environ.get("DRJIT_LIBLLVM_PATH", LLVM))

    common = ["--point-light", a.point_light, "--size", f"{a.size}x{a.size}", "--spp",
              str(a.spp), "--threads", str(a.threads), "--quiet"]
    orbit = os.path.join(a.work, "orbit")
    subprocess.run([a.lumiere, "render", a.mesh, "--orbit", "1", "--out-dir", orbit,
                    "--view-format", "exr",
                    "--direct", "area", "--samples", "1", "--max-depth", "1", "--spp", "1",
                    "--size", f"{a.size}x{a.size}", "--point-light", a.point_light, "--quiet"],
                   check=True)
    cams = os.path.join(orbit, "transforms.json")
    stats = os.path.join(a.work, "stats.json")
    lum_dir, mi_dir = os.path.join(a.work, "lumiere"), os.path.join(a.work, "mitsuba")
    lum_cmd = [a.lumiere, "render", a.mesh, "--cameras", cams, "--out-dir", lum_dir,
               "--stats", stats, "--direct", "mis", "--samples", "1", "--max-depth", "5",
               "--russian-roulette", "off", "--embree-robust", "off"] + common \
        + shlex.split(a.lumiere_args)
    mi_cmd = [sys.executable, os.path.join(HERE, "mitsuba_views.py"), a.mesh, cams,
              "--point-light", a.point_light, "--spp", str(a.spp), "--threads", str(a.threads),
              "--integrator", "path", "--max-depth", "6", "--rr-depth", "100",
              "--out-dir", mi_dir]

    def lumiere():
        subprocess.run(lum_cmd, check=True, stdout=subprocess.DEVNULL)
        return json.load(open(stats))["seconds"]["render"]

    def mitsuba():
        out = subprocess.run(mi_cmd, check=True, env=env, capture_output=True, text=True)
        return json.loads(out.stdout.strip().splitlines()[-1])["render_total"]

    print("warm-up (untimed): Mitsuba", round(mitsuba(), 2), "s", flush=True)
    lt, mt = [], []
    for r in range(a.rounds):
        lt.append(lumiere())
        mt.append(mitsuba())
        print(f"round {r + 1}: lumiere {lt[-1]:.3f} s, Mitsuba {mt[-1]:.3f} s, "
              f"ratio {lt[-1] / mt[-1]:.3f}", flush=True)
    ratios = [x / y for x, y in zip(lt, mt)]
    print(f"\n{a.mesh}, {a.size}x{a.size}, {a.spp} spp, path depth 5, {a.threads} threads, "
          f"{a.rounds} rounds:")
    print(f"  lumiere render median {statistics.median(lt):.3f} s ({min(lt):.3f}-{max(lt):.3f})")
    print(f"  Mitsuba render median {statistics.median(mt):.3f} s ({min(mt):.3f}-{max(mt):.3f})")
    print(f"  lumiere/Mitsuba median {statistics.median(ratios):.3f} "
          f"({min(ratios):.3f}-{max(ratios):.3f})")
    lum_img = sorted(f for f in os.listdir(lum_dir) if f.endswith((".exr", ".pfm")))
    mi_img = sorted(f for f in os.listdir(mi_dir) if f.endswith(".exr"))
    if lum_img and mi_img:
        cmp = subprocess.run([a.lumiere, "compare", os.path.join(lum_dir, lum_img[0]),
                              os.path.join(mi_dir, mi_img[0])], capture_output=True, text=True)
        print("  lumiere against Mitsuba's image:", cmp.stdout.strip() or cmp.stderr.strip())


if __name__ == "__main__":
    main()
