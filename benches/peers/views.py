"""Many views of one large mesh: lumiere in one process (`--cameras`), lumiere in one process
per view (load and build paid per view), and Mitsuba 3 from one load (mitsuba_views.py), in
interleaved rounds; whole-process wall times, their medians and the ratios of each round. Each
lumiere process also writes `--stats`, and every round prints where lumiere's time went (load,
BVH build, the CPU seconds and the seconds waited for a CPU taken by other processes of the two
together, the views' render, its CPU seconds and its threads' seconds waited), summed over the
processes of a runner.

    python3 benches/peers/views.py MESH.ply [--views 16] [--size 128] [--spp 4] [--threads 2] \
        [--rounds 3] [--point-light 3,4,5,60,60,60] [--lumiere target/release/lumiere] \
        [--no-mitsuba] [--work /tmp/lumiere-views]

The views are an orbit that lumiere writes first (`--orbit N`, its transforms.json); every
runner then renders those views: direct light from the point light (lumiere: `--direct area
--samples 1 --max-depth 1`; Mitsuba: `direct`, one emitter sample, no BSDF sample), 4 samples per
pixel, the given threads. Needs Mitsuba (benches/peers/setup.sh) unless --no-mitsuba.
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))


def wall(cmd):
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - t0


def parts(stats_file):
    """Load, build, their CPU and wait seconds, render, render CPU and render wait seconds of one
    `--stats` file."""
    with open(stats_file) as f:
        s = json.load(f)["seconds"]
    keys = ["load", "build", "before_views_cpu", "before_views_wait", "render", "render_cpu",
            "render_wait"]
    return {k: s.get(k) or 0.0 for k in keys}


def add(a, b):
    return {k: a.get(k, 0.0) + v for k, v in b.items()}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("mesh")
    ap.add_argument("--views", type=int, default=16)
    ap.add_argument("--size", type=int, default=128)
    ap.add_argument("--spp", type=int, default=4)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--point-light", default="3,4,5,60,60,60")
    ap.add_argument("--lumiere", default="target/release/lumiere")
    ap.add_argument("--no-mitsuba", action="store_true")
    ap.add_argument("--work", default="/tmp/lumiere-views")
    a = ap.parse_args()

    settings = ["--point-light", a.point_light, "--size", f"{a.size}x{a.size}",
                "--spp", str(a.spp), "--direct", "area", "--samples", "1", "--max-depth", "1",
                "--threads", str(a.threads), "--quiet"]
    orbit = os.path.join(a.work, "orbit")
    # Untimed: writes the orbit's transforms.json (and renders its views once).
    subprocess.run([a.lumiere, "render", a.mesh, "--orbit", str(a.views), "--out-dir", orbit]
                   + settings, check=True)
    cams = os.path.join(orbit, "transforms.json")

    stats = os.path.join(a.work, "stats.json")
    breakdown = {}

    def one_process():
        t = wall([a.lumiere, "render", a.mesh, "--cameras", cams, "--out-dir",
                  os.path.join(a.work, "one"), "--stats", stats] + settings)
        breakdown["one process"] = parts(stats)
        return t

    def per_view_processes():
        t, b = 0.0, {}
        for k in range(a.views):
            t += wall([a.lumiere, "render", a.mesh, "--cameras", cams, "--frames", str(k),
                       "--out-dir", os.path.join(a.work, "each"), "--stats", stats] + settings)
            b = add(b, parts(stats))
        breakdown[f"{a.views} processes"] = b
        return t

    def mitsuba():
        return wall([sys.executable, os.path.join(HERE, "mitsuba_views.py"), a.mesh, cams,
                     "--point-light", a.point_light, "--spp", str(a.spp),
                     "--threads", str(a.threads)])

    runners = {"lumiere, one process": one_process,
               f"lumiere, {a.views} processes": per_view_processes}
    if not a.no_mitsuba:
        runners["Mitsuba 3, one process"] = mitsuba
    times = {name: [] for name in runners}
    for r in range(a.rounds):
        for name, run in runners.items():
            times[name].append(run())
        row = {name: round(t[-1], 2) for name, t in times.items()}
        print(f"round {r + 1}: {json.dumps(row)}", flush=True)
        for name, b in breakdown.items():
            print(f"  {name}: " + ", ".join(f"{k} {v:.2f}" for k, v in b.items()), flush=True)
    one = times["lumiere, one process"]
    print(f"\n{a.views} views of {a.mesh}, {a.size}x{a.size}, {a.spp} spp, {a.threads} threads:")
    for name, t in times.items():
        ratios = [x / y for x, y in zip(one, t)]
        print(f"  {name:28s} median {statistics.median(t):7.2f} s (min {min(t):.2f}, "
              f"max {max(t):.2f}); one process / this, per round: "
              + ", ".join(f"{q:.3f}" for q in ratios))


if __name__ == "__main__":
    main()
