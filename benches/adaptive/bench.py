"""Adaptive sampling against uniform spp: the time each needs to reach an image relMSE.

    python3 benches/adaptive/bench.py [--scene scenes/cornell-box-glossy.toml] [--size 128]
        [--sampler zsobol] [--uniform 16,32,64,128,256] [--targets 0.15,0.1]
        [--min-spp 16] [--max-spp 1024] [--reference-spp 2048] [--rounds 3]
        [--emitter-above 5] [--adaptive-args "--error-batches 4"] [--out /tmp/lumiere-adaptive]
        [-- EXTRA RENDER OPTIONS]

Renders a converged reference once (cached: uniform, `--reference-spp`, an independent seed, with
its own error estimate), then per round every uniform rung and every adaptive target
(`--target-error E --min-spp N --max-spp M`), interleaved so that load from other processes hits
both alike; round r uses seed r. Images are written as PFM and compared here, in the gray value
Y = (r + g + b)/3 that the renderer's error estimate is about:

    relMSE = mean over the masked pixels of (Y - Y_ref)^2 / (|Y_ref| + 0.01)^2 - that of the
             reference's own noise (its estimated relative variance, which the difference holds too)

The mask leaves out the emitter (reference Y above `--emitter-above`) and the pixels next to it.
The estimate is the render's own (`error.image_rel_mse` of `--stats`: sigma_i^2 over the median
of the pixel's 3x3 neighbourhood of means, `src/film/variance.rs`, corrected for the plan's
selection, `film::pooled::selection_factors`) taken over the same pixels, from its `--error-out` image
(which carries the correction). The uncorrected column scales that masked estimate by the
render's own uncorrected / corrected image estimate over the whole image
(`error.image_rel_mse_uncorrected` over `error.image_rel_mse`). Time is the render loop's,
wall (`seconds.render` of `--stats`) and processor (`cpu_seconds.render`: user + system of all
threads, which load from other processes moves less). The time (and the samples) uniform sampling
needs for an adaptive run's relMSE comes from a least-squares line through (log relMSE, log
seconds) (or log spp) of the same round's uniform rungs; the table gives, per target, the median
over rounds of adaptive / uniform, with the smallest and largest round beside it, and the median
of measured / estimated relMSE.
"""

import argparse
import array
import json
import math
import os
import statistics
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
EPS = 0.01


def run(cmd):
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit(f"failed: {' '.join(cmd)}\n{p.stderr}")
    return p


def read_pfm(path):
    """(width, height, flat list of floats, 3 per pixel) of a colour PFM."""
    with open(path, "rb") as f:
        if f.readline().strip() != b"PF":
            sys.exit(f"{path}: not a colour PFM")
        w, h = map(int, f.readline().split())
        scale = float(f.readline())
        data = array.array("f")
        data.frombytes(f.read(4 * 3 * w * h))
    if (scale > 0) != (sys.byteorder == "big"):
        data.byteswap()
    return w, h, data


def gray(data):
    return [(data[3 * i] + data[3 * i + 1] + data[3 * i + 2]) / 3 for i in range(len(data) // 3)]


def fit_log_log(points):
    """Least-squares log t = a + b log e through (e, t) points: returns t(e)."""
    xs = [math.log(e) for e, _ in points]
    ys = [math.log(t) for _, t in points]
    mx, my = statistics.fmean(xs), statistics.fmean(ys)
    b = sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sum((x - mx) ** 2 for x in xs)
    a = my - b * mx
    return lambda e: math.exp(a + b * math.log(e))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--scene", default=os.path.join(ROOT, "scenes", "cornell-box-glossy.toml"))
    ap.add_argument("--lumiere", default=os.path.join(ROOT, "target", "release", "lumiere"))
    ap.add_argument("--size", type=int, default=128)
    ap.add_argument("--sampler", default="zsobol")
    ap.add_argument("--uniform", default="16,32,64,128,256")
    ap.add_argument("--targets", default="0.15,0.1")
    ap.add_argument("--min-spp", type=int, default=16)
    ap.add_argument("--max-spp", type=int, default=1024)
    ap.add_argument("--reference-spp", type=int, default=2048)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--emitter-above", type=float, default=5.0)
    ap.add_argument("--adaptive-args", default="", help="more render options for the adaptive runs")
    ap.add_argument("--out", default="/tmp/lumiere-adaptive")
    ap.add_argument("extra", nargs="*", help="render options for every render (after --)")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    L, size = a.lumiere, f"{a.size}x{a.size}"
    common = [a.scene, "--size", size, "--sampler", a.sampler, "--threads", str(a.threads),
              "--quiet", *a.extra]
    tag = os.path.splitext(os.path.basename(a.scene))[0] + "-" + "_".join(a.extra).replace("-", "")
    ref = os.path.join(a.out, f"reference-{tag}-{a.size}-{a.reference_spp}.pfm")
    ref_err = ref[:-4] + "-error.pfm"
    if not (os.path.exists(ref) and os.path.exists(ref_err)):
        print(f"reference: {a.reference_spp} spp -> {ref}", file=sys.stderr)
        run([L, "render", *common, "--spp", str(a.reference_spp), "--seed", "1000003",
             "--error-out", ref_err, "-o", ref])
    w, h, ref_data = read_pfm(ref)
    y_ref = gray(ref_data)
    _, _, ref_e = read_pfm(ref_err)
    emitter = [y > a.emitter_above for y in y_ref]
    keep = []
    for i in range(w * h):
        x, y = i % w, i // w
        near = any(emitter[v * w + u] for v in range(max(0, y - 1), min(h, y + 2))
                   for u in range(max(0, x - 1), min(w, x + 2)))
        if not near:
            keep.append(i)
    ref_noise = statistics.fmean(ref_e[3 * i] ** 2 for i in keep)

    def rel_mse(path):
        _, _, d = read_pfm(path)
        y = gray(d)
        m = statistics.fmean((y[i] - y_ref[i]) ** 2 / (abs(y_ref[i]) + EPS) ** 2 for i in keep)
        return m - ref_noise

    def estimated_rel_mse(y, e):
        """The render's image estimate (src/film/variance.rs, image_rel_mse) over the masked
        pixels: sigma_i^2 from the error image, over the 3x3 median of the gray values."""
        total = 0.0
        for i in keep:
            x, yy = i % w, i // w
            near = [y[v * w + u] for v in range(max(0, yy - 1), min(h, yy + 2))
                    for u in range(max(0, x - 1), min(w, x + 2))]
            var = (e[3 * i] * (abs(y[i]) + EPS)) ** 2
            total += var / (abs(statistics.median(near)) + EPS) ** 2
        return total / len(keep)

    def one(name, extra, seed, error_out=False):
        img = os.path.join(a.out, f"{tag}-{name}.pfm")
        st = os.path.join(a.out, f"{tag}-{name}.json")
        err = os.path.join(a.out, f"{tag}-{name}-error.pfm")
        cmd = [L, "render", *common, *extra, "--seed", str(seed), "-o", img, "--stats", st]
        if error_out:
            cmd += ["--error-out", err]
        run(cmd)
        s = json.load(open(st))
        r = {"seconds": s["seconds"]["render"], "cpu": s["cpu_seconds"]["render"],
             "relmse": rel_mse(img),
             "mean_spp": s.get("adaptive", {}).get("mean_spp", s["spp"])}
        if error_out:
            _, _, e = read_pfm(err)
            _, _, d = read_pfm(img)
            r["estimated"] = estimated_rel_mse(gray(d), e)
            r["reported"] = s["error"]["image_rel_mse"]
            u = s["error"].get("image_rel_mse_uncorrected")
            r["uncorrected"] = r["estimated"] * (u / r["reported"] if u else 1.0)
            r["at_max"] = s["adaptive"]["pixels_at_max_spp"]
        return r

    uniform = [int(x) for x in a.uniform.split(",")]
    targets = [float(x) for x in a.targets.split(",")]
    res = {}
    for r in range(a.rounds):
        for n in uniform:
            res.setdefault(("uniform", n), []).append(one(f"u{n}", ["--spp", str(n)], r))
        for t in targets:
            extra = ["--target-error", str(t), "--min-spp", str(a.min_spp), "--max-spp",
                     str(a.max_spp), *a.adaptive_args.split()]
            res.setdefault(("adaptive", t), []).append(one(f"a{t}", extra, r, True))
        print(f"round {r + 1}/{a.rounds} done", file=sys.stderr)

    med = lambda k, f: statistics.median(x[f] for x in res[k])
    ratios = {}
    for t in targets:
        ratios[t] = []
        for r in range(a.rounds):
            u = [res[("uniform", n)][r] for n in uniform]
            fit = lambda f: fit_log_log([(x["relmse"], x[f]) for x in u])
            spp = fit_log_log([(x["relmse"], n) for x, n in zip(u, uniform)])
            ad = res[("adaptive", t)][r]
            e = ad["relmse"]
            ratios[t].append((ad["seconds"] / fit("seconds")(e), ad["relmse"] / ad["estimated"],
                              ad["cpu"] / fit("cpu")(e), ad["mean_spp"] / spp(e),
                              ad["relmse"] / ad["uncorrected"]))

    lo_hi = lambda v: f"{min(v):.2f}–{max(v):.2f}"
    lines = [f"Scene {os.path.relpath(a.scene, ROOT)} {' '.join(a.extra)}, {size}, sampler "
             f"{a.sampler}, {a.threads} threads, {a.rounds} rounds (seeds 0..{a.rounds - 1}); "
             f"reference {a.reference_spp} spp (its estimated relMSE {ref_noise:.2e}, subtracted); "
             f"{w * h - len(keep)} emitter pixels and neighbours left out.",
             "", "| run | mean spp | render s | cpu s | relMSE (gray) | measured / estimated | "
             "uncorrected | adaptive / uniform time at equal relMSE | processor time | samples |",
             "|---|--:|--:|--:|--:|--:|--:|--:|--:|--:|"]
    for n in uniform:
        k = ("uniform", n)
        lines.append(f"| uniform {n} spp | {n} | {med(k, 'seconds'):.3f} | {med(k, 'cpu'):.2f} | "
                     f"{med(k, 'relmse'):.3e} | | | | | |")
    for t in targets:
        k = ("adaptive", t)
        tr, er, cr, sr, ur = ([x[j] for x in ratios[t]] for j in range(5))
        lines.append(f"| adaptive E = {t} | {med(k, 'mean_spp'):.1f} | {med(k, 'seconds'):.3f} | "
                     f"{med(k, 'cpu'):.2f} | {med(k, 'relmse'):.3e} | "
                     f"{statistics.median(er):.2f} ({lo_hi(er)}) | "
                     f"{statistics.median(ur):.2f} ({lo_hi(ur)}) | "
                     f"**{statistics.median(tr):.2f}** ({lo_hi(tr)}) | "
                     f"**{statistics.median(cr):.2f}** ({lo_hi(cr)}) | "
                     f"{statistics.median(sr):.2f} ({lo_hi(sr)}) |")
    table = "\n".join(lines)
    print(table)
    with open(os.path.join(a.out, f"table-{tag}.md"), "w") as f:
        f.write(table + "\n")
    with open(os.path.join(a.out, f"results-{tag}.json"), "w") as f:
        json.dump({f"{k[0]}/{k[1]}": v for k, v in res.items()}, f, indent=1)


if __name__ == "__main__":
    main()
