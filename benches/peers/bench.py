"""Side-by-side timings of lumiere and its peers on the same scenes, same machine, same run.

    python3 benches/peers/bench.py [--runs 5] [--lumiere target/release/lumiere] [--out DIR]

Each round runs every configuration once, in the same order (peers and lumiere interleaved), so
load from other processes hits all of them alike; the table reports medians over the rounds and,
per round, the ratio lumiere/peer of that round's two timings (median of those ratios).
Timed quantity: render time as each program reports it where it can (lumiere's stats JSON
`seconds.render`, Mitsuba's `mi.render` + evaluation after a warm-up render in the same
process), and wall time of the whole process for Embree's `pathtracer` (it reports no timings;
its scene load and build of 17 quads is negligible), compared with lumiere's wall time.
Also checks the images agree (mean radiance; `lumiere compare`) so the comparison is fair.

The floor of each row: once per round, lumiere renders the row again with `--floor`, which times
a bare loop of its tracer over that render's own queries (the same rays in the same packet forms,
on the same threads; `src/bench/floor.rs`). floor/peer is the ratio lumiere would reach if its own
code (sampling, shading, film) took no time at all: a target below it is out of reach for any
change to lumiere's code. `--no-floor` skips these runs.
"""

import argparse
import json
import os
import shlex
import statistics
import struct
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
SCENE = os.path.join(ROOT, "scenes", "cornell-box.toml")
ECS_DIR = "/usr/share/doc/embree3/models"
ECS = os.path.join(ECS_DIR, "cornell_box.ecs")
LLVM = "/usr/lib/x86_64-linux-gnu/libLLVM.so.19.1"


def read_ecs(path):
    """The pathtracer's options file: OBJ, point light, camera."""
    toks = open(path).read().split()
    out, i = {}, 0
    while i < len(toks):
        t = toks[i].lstrip("-")
        if t == "i":
            out["obj"] = os.path.join(os.path.dirname(path), toks[i + 1]); i += 2
        elif t == "pointlight":
            out["light"] = [float(x) for x in toks[i + 1:i + 7]]; i += 7
        elif t in ("vp", "vi", "vu"):
            out[t] = [float(x) for x in toks[i + 1:i + 4]]; i += 4
        elif t == "fov":
            out["fov"] = float(toks[i + 1]); i += 2
        else:
            i += 1
    return out


def lumiere_rows():
    """lumiere's scene and integrator arguments for each row: direct light (area, one light sample,
    depth 1); MIS path tracing to depth 5, its light samples by solid angle (`mis`) and by area
    (`mis-area`, Mitsuba's light strategy for mesh lights); and the point-light box of Embree's
    tutorial (its OBJ, light and camera from cornell_box.ecs) to path length 5."""
    ecs = read_ecs(ECS)
    return {
        "direct": [SCENE, "--direct", "area", "--samples", "1", "--max-depth", "1"],
        "path": [SCENE, "--direct", "mis", "--samples", "1", "--max-depth", "5"],
        "path-area": [SCENE, "--direct", "mis-area", "--samples", "1", "--max-depth", "5"],
        "embree": [ecs["obj"], "--point-light", csv(ecs["light"]), "--eye", csv(ecs["vp"]),
                   "--look-at", csv(ecs["vi"]), "--up", csv(ecs["vu"]), "--fov",
                   repr(ecs["fov"]), "--direct", "area", "--samples", "1", "--max-depth", "5",
                   # The tutorial has no Russian roulette: both trace every path to its end.
                   "--russian-roulette", "off"],
    }


def csv(v):
    return ",".join(repr(x) for x in v)


def read_pfm(path):
    with open(path, "rb") as f:
        assert f.readline().strip() == b"PF"
        w, h = map(int, f.readline().split())
        scale = float(f.readline())
        data = f.read()
    fmt = ("<" if scale < 0 else ">") + "f" * (w * h * 3)
    return w, h, struct.unpack(fmt, data)


def read_ppm(path):
    with open(path, "rb") as f:
        data = f.read()
    parts, pos = [], 0
    while len(parts) < 4:
        while data[pos:pos + 1].isspace():
            pos += 1
        start = pos
        while not data[pos:pos + 1].isspace():
            pos += 1
        parts.append(data[start:pos])
    pos += 1
    w, h = int(parts[1]), int(parts[2])
    return w, h, data[pos:pos + w * h * 3]


def mean(vals):
    return sum(vals) / len(vals)


def run(cmd, env=None):
    t0 = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True, env=env)
    wall = time.perf_counter() - t0
    if p.returncode != 0:
        sys.exit(f"failed: {' '.join(cmd)}\n{p.stderr}")
    return wall, p.stdout


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--lumiere", default=os.path.join(ROOT, "target", "release", "lumiere"))
    ap.add_argument("--out", default="/tmp/lumiere-peers")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--spp", type=int, default=64)
    ap.add_argument("--size", type=int, default=512)
    ap.add_argument("--only", help="comma-separated subset: direct,path,path-area,embree")
    ap.add_argument("--no-scalar", action="store_true", help="skip Mitsuba's scalar_rgb rows")
    ap.add_argument("--no-floor", action="store_true",
                    help="skip the runs that time the bare tracer over each row's rays")
    ap.add_argument("--lumiere-args", default="",
                    help="extra arguments for every lumiere render, e.g. '--embree-robust off' "
                         "(the peers run Embree in its default, non-robust mode)")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    env = dict(os.environ, DRJIT_LIBLLVM_PATH=os.environ.get("DRJIT_LIBLLVM_PATH", LLVM))
    L, T, S, N = a.lumiere, str(a.threads), str(a.spp), a.size
    size = f"{N}x{N}"

    def lum(tag, args):
        out = os.path.join(a.out, f"lumiere-{tag}.pfm")
        st = os.path.join(a.out, f"lumiere-{tag}.json")
        cmd = [L, "render", *args, "--spp", S, "--size", size, "--threads", T,
               "--quiet", "--stats", st, "-o", out, *shlex.split(a.lumiere_args)]
        def go():
            wall, _ = run(cmd)
            s = json.load(open(st))
            return {"render": s["seconds"]["render"], "wall": wall, "rays": s["rays"]}
        fst = os.path.join(a.out, f"lumiere-{tag}-floor.json")
        fcmd = [L, "render", *args, "--spp", S, "--size", size, "--threads", T, "--quiet",
                "--stats", fst, "-o", os.path.join(a.out, f"lumiere-{tag}-floor.pfm"),
                "--floor", *shlex.split(a.lumiere_args)]
        def floor():
            run(fcmd)
            s = json.load(open(fst))
            return {"floor": s["seconds"]["floor"], "render": s["seconds"]["render"]}
        return " ".join(cmd), out, go, " ".join(fcmd), floor

    def mitsuba(variant, integ):
        out = os.path.join(a.out, f"mitsuba-{variant}-{integ}.exr")
        cmd = [sys.executable, os.path.join(HERE, "mitsuba_render.py"), SCENE, "--variant",
               variant, "--integrator", integ, "--spp", S, "--size", str(N), "--threads", T,
               "--max-depth", "6", "--rr-depth", "3", "--warmup", "--out", out]
        def go():
            wall, stdout = run(cmd, env)
            r = json.loads(stdout.strip().splitlines()[-1])
            return {"render": r["render"], "wall": wall}
        return " ".join(cmd), out, go

    def embree():
        out = os.path.join(a.out, "embree-pathtracer.ppm")
        cmd = ["pathtracer", "-c", ECS, "--size", str(N), str(N), "--spp", S,
               "--max-path-length", "5", "--threads", T, "-o", out]
        def go():
            wall, _ = run(cmd)
            return {"render": wall, "wall": wall}
        return " ".join(cmd), out, go

    rows = lumiere_rows()
    # Targets for lumiere/peer: direct light at most 1.2 in lumiere's default (robust) mode and
    # 1.0 in the peers' (--embree-robust off), path tracing 1.0, the point-light box 0.8.
    robust_off = "--embree-robust off" in " ".join(shlex.split(a.lumiere_args))
    groups = {
        "direct": ("Direct light, area light, 1 light sample", 1.0 if robust_off else 1.2,
                   lum("direct", rows["direct"]),
                   [("Mitsuba llvm_ad_rgb direct", mitsuba("llvm_ad_rgb", "direct"), True),
                    ("Mitsuba scalar_rgb direct", mitsuba("scalar_rgb", "direct"), False)]),
        "path": ("Path tracing, depth 5 (Mitsuba max_depth 6)", 1.0,
                 lum("path", rows["path"]),
                 [("Mitsuba llvm_ad_rgb path", mitsuba("llvm_ad_rgb", "path"), True),
                  ("Mitsuba scalar_rgb path", mitsuba("scalar_rgb", "path"), False)]),
        "path-area": ("Path tracing, depth 5, light samples by area (mis-area)", 1.0,
                      lum("path-area", rows["path-area"]),
                      [("Mitsuba llvm_ad_rgb path", mitsuba("llvm_ad_rgb", "path"), True)]),
        "embree": ("Point-light Cornell box, path length 5", 0.8,
                   lum("embree", rows["embree"]),
                   [("Embree pathtracer", embree(), True)]),
    }
    if a.no_scalar:
        for g, (t, tg, l, peers) in list(groups.items()):
            groups[g] = (t, tg, l, [p for p in peers if "scalar" not in p[0]])
    if a.only:
        groups = {k: v for k, v in groups.items() if k in a.only.split(",")}
    times = {}
    for r in range(a.runs):
        for g, (_, _, lcfg, peers) in groups.items():
            for name, (_, _, go), _ in peers:
                times.setdefault((g, name), []).append(go())
                times.setdefault((g, "lumiere"), []).append(lcfg[2]())
            if not a.no_floor:
                times.setdefault((g, "floor"), []).append(lcfg[4]())
            print(f"round {r + 1}/{a.runs} {g} done", file=sys.stderr)

    lines = ["| Scene / settings | Peer | peer s (median) | lumiere s (median) | lumiere/peer "
             "(median of per-round ratios) | target | floor s (median) | floor/peer | "
             "lumiere/floor |", "|---|---|---|---|---|---|---|---|---|"]
    for g, (title, target, lcfg, peers) in groups.items():
        lt = times[(g, "lumiere")]
        for k, (name, pcfg, targeted) in enumerate(peers):
            pt = times[(g, name)]
            key = "wall" if g == "embree" else "render"
            # lumiere ran once after each peer run; pair run i of the peer with the lumiere run
            # right after it.
            lpair = lt[k::len(peers)]
            ratios = [l[key] / p[key] for l, p in zip(lpair, pt)]
            ok = statistics.median(ratios) <= target
            # The floor's run of the same round, against this round's peer and lumiere times.
            ft = times.get((g, "floor"), [])
            if ft:
                fmed = statistics.median(f["floor"] for f in ft)
                fpeer = statistics.median(f["floor"] / p[key] for f, p in zip(ft, pt))
                lfloor = statistics.median(l[key] / f["floor"] for f, l in zip(ft, lpair))
                floor_cols = f" {fmed:.3f} | {fpeer:.3f} | {lfloor:.2f} |"
            else:
                floor_cols = " – | – | – |"
            lines.append(
                f"| {title} | {name} | {statistics.median(p[key] for p in pt):.3f} | "
                f"{statistics.median(l[key] for l in lpair):.3f} | "
                f"{statistics.median(ratios):.3f} | "
                + (f"≤ {target} {'met' if ok else 'NOT met'}" if targeted else "(reference)")
                + " |" + floor_cols)
    table = "\n".join(lines)

    # Fairness: the images must show the same thing.
    checks = []
    for g, (_, _, lcfg, peers) in groups.items():
        lw, lh, lpix = read_pfm(lcfg[1])
        for name, pcfg, _ in peers:
            if pcfg[1].endswith(".exr"):
                p = subprocess.run([L, "compare", lcfg[1], pcfg[1], "--json"],
                                   capture_output=True, text=True)
                m = json.loads(p.stdout) if p.returncode == 0 else {}
                conv = os.path.join(a.out, "peer.pfm")
                # Mean radiance of the peer image, through lumiere's own reader (EXR -> PFM).
                subprocess.run([sys.executable, "-c",
                                "import mitsuba as mi, sys; mi.set_variant('scalar_rgb');"
                                "mi.Bitmap(sys.argv[1]).write(sys.argv[2])", pcfg[1], conv],
                               check=True, env=env)
                _, _, ppix = read_pfm(conv)
                lm, pm = mean(lpix), mean(ppix)
                checks.append(f"| {name} | {pm:.5f} | {lm:.5f} | {lm / pm - 1:+.2%} | "
                              f"{m.get('rmse', float('nan')):.4g} | {m.get('flip', float('nan')):.4g} |")
            else:
                # The pathtracer writes 8-bit values clamped to [0, 1] without gamma: compare
                # lumiere's image after the same clamp.
                pw, ph, data = read_ppm(pcfg[1])
                pm = mean(data) / 255.0
                lm = mean([min(max(v, 0.0), 1.0) for v in lpix])
                checks.append(f"| {name} (clamped to [0,1]) | {pm:.5f} | {lm:.5f} | "
                              f"{lm / pm - 1:+.2%} | – | – |")
    check = ("| Peer image | peer mean | lumiere mean | difference | RMSE | FLIP |\n"
             "|---|---|---|---|---|---|\n" + "\n".join(checks))
    cmds = []
    for g, (_, _, lcfg, peers) in groups.items():
        cmds.append(lcfg[0])
        if not a.no_floor:
            cmds.append(lcfg[3])
        cmds.extend(p[1][0] for p in peers)
    report = (f"{table}\n\n{check}\n\nCommands ({a.runs} interleaved rounds):\n\n"
              + "\n".join(f"    {c}" for c in cmds) + "\n")
    print(report)
    with open(os.path.join(a.out, "table.md"), "w") as f:
        f.write(report)
    with open(os.path.join(a.out, "times.json"), "w") as f:
        json.dump({f"{g}/{n}": v for (g, n), v in times.items()}, f, indent=1)


if __name__ == "__main__":
    main()
