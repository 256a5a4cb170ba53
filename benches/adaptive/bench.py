"""Adaptive sampling against uniform spp: the time each needs to reach an image relMSE.

    python3 benches/adaptive/bench.py [--scene scenes/cornell-box-glossy.toml] [--size 128]
        [--sampler zsobol] [--uniform 16,32,64,128] [--targets 0.2,0.1,0.05]
        [--reference-spp 2048] [--rounds 3] [--out /tmp/lumiere-adaptive]

Renders a converged reference once (cached), then per round every uniform rung and every
adaptive target (interleaved, so load from other processes hits both alike), with
`--target-error E --min-spp 16 --max-spp 1024`. relMSE comes from `lumiere compare --json`
against the reference; time is the render loop's (`seconds.render` of `--stats`). The time
uniform sampling needs for an adaptive run's relMSE is interpolated in log-log between the
uniform rungs that bracket it; the table gives adaptive time / that time.
"""

import argparse
import json
import math
import os
import statistics
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))


def run(cmd):
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit(f"failed: {' '.join(cmd)}\n{p.stderr}")
    return p


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--scene", default=os.path.join(ROOT, "scenes", "cornell-box-glossy.toml"))
    ap.add_argument("--lumiere", default=os.path.join(ROOT, "target", "release", "lumiere"))
    ap.add_argument("--size", type=int, default=128)
    ap.add_argument("--sampler", default="zsobol")
    ap.add_argument("--uniform", default="16,32,64,128,256")
    ap.add_argument("--targets", default="0.2,0.1,0.05")
    ap.add_argument("--min-spp", type=int, default=16)
    ap.add_argument("--max-spp", type=int, default=1024)
    ap.add_argument("--reference-spp", type=int, default=2048)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--out", default="/tmp/lumiere-adaptive")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    L, size = a.lumiere, f"{a.size}x{a.size}"
    common = [a.scene, "--size", size, "--sampler", a.sampler, "--threads", str(a.threads), "--quiet"]
    ref = os.path.join(a.out, f"reference-{a.size}-{a.reference_spp}.exr")
    if not os.path.exists(ref):
        print(f"reference: {a.reference_spp} spp -> {ref}", file=sys.stderr)
        run([L, "render", *common, "--spp", str(a.reference_spp), "--seed", "1000003", "-o", ref])

    def one(tag, extra, seed):
        img = os.path.join(a.out, f"{tag}.exr")
        st = os.path.join(a.out, f"{tag}.json")
        run([L, "render", *common, *extra, "--seed", str(seed), "-o", img, "--stats", st])
        s = json.load(open(st))
        m = json.loads(run([L, "compare", img, ref, "--json"]).stdout)
        spp = s.get("adaptive", {}).get("mean_spp", s["spp"])
        return {"seconds": s["seconds"]["render"], "relmse": m["rel_mse"], "mean_spp": spp}

    uniform = [int(x) for x in a.uniform.split(",")]
    targets = [float(x) for x in a.targets.split(",")]
    res = {}
    for r in range(a.rounds):
        for n in uniform:
            res.setdefault(("uniform", n), []).append(one(f"u{n}", ["--spp", str(n)], r))
        for t in targets:
            extra = ["--target-error", str(t), "--min-spp", str(a.min_spp), "--max-spp", str(a.max_spp)]
            res.setdefault(("adaptive", t), []).append(one(f"a{t}", extra, r))
        print(f"round {r + 1}/{a.rounds} done", file=sys.stderr)

    med = lambda k, f: statistics.median(x[f] for x in res[k])
    upts = [(med(("uniform", n), "seconds"), med(("uniform", n), "relmse")) for n in uniform]

    def uniform_time_for(e):
        for (t0, e0), (t1, e1) in zip(upts, upts[1:]):
            if e1 <= e <= e0:
                w = math.log(e / e0) / math.log(e1 / e0)
                return math.exp(math.log(t0) + w * (math.log(t1) - math.log(t0)))
        return None

    lines = [f"Scene {os.path.relpath(a.scene, ROOT)}, {size}, sampler {a.sampler}, {a.threads} threads, "
             f"medians of {a.rounds} rounds (seeds 0..{a.rounds - 1}); reference {a.reference_spp} spp.",
             "", "| run | mean spp | render s | relMSE | uniform s at this relMSE | adaptive / uniform |",
             "|---|--:|--:|--:|--:|--:|"]
    for n in uniform:
        k = ("uniform", n)
        lines.append(f"| uniform {n} spp | {n} | {med(k, 'seconds'):.3f} | {med(k, 'relmse'):.3e} | | |")
    for t in targets:
        k = ("adaptive", t)
        e, s = med(k, "relmse"), med(k, "seconds")
        u = uniform_time_for(e)
        ratio = f"{s / u:.2f}" if u else "outside the uniform ladder"
        lines.append(f"| adaptive E = {t} | {med(k, 'mean_spp'):.1f} | {s:.3f} | {e:.3e} | "
                     f"{u:.3f} |" if u else f"| adaptive E = {t} | {med(k, 'mean_spp'):.1f} | {s:.3f} | {e:.3e} | — |")
        lines[-1] += f" {ratio} |"
    table = "\n".join(lines)
    print(table)
    with open(os.path.join(a.out, "table.md"), "w") as f:
        f.write(table + "\n")
    with open(os.path.join(a.out, "results.json"), "w") as f:
        json.dump({f"{k[0]}/{k[1]}": v for k, v in res.items()}, f, indent=1)


if __name__ == "__main__":
    main()
