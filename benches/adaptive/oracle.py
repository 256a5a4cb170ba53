"""The most any allocation of samples over the pixels can save against uniform sampling.

    python3 benches/adaptive/oracle.py REFERENCE.pfm [--error REFERENCE-error.pfm]
        [--reference-spp 2048] [--batches 8] [--min-spp 16] [--max-spp 1024]
        [--targets 0.15,0.1] [--emitter-above 5]

Reads a converged render and its error image (`--error-out`, as `bench.py` caches them:
`reference-<scene>-<size>-<spp>.pfm` and `...-error.pfm`) and takes each pixel's per-sample
relative variance from them, over the median of the pixel's 3x3 neighbourhood of gray values as
the renderer does:

    q_i = N_ref (e_i (|Y_i| + 0.01))^2 / (|median_i| + 0.01)^2

over the pixels that bench.py compares (the emitter and its neighbours left out). Uniform sampling
reaches image relMSE T with N_u = mean(q) / T samples per pixel; the allocation that minimizes the
image's relMSE for a number of samples (n_i proportional to sqrt(q_i), Neyman 1934) with
N_o = mean(sqrt q)^2 / T, so N_o / N_u = mean(sqrt q)^2 / mean(q) is the bound on the saving in
samples of any planner that knew every q_i exactly. `e_i` has B - 1 degrees of freedom (B error
batches), which makes mean(sqrt q) read low by c4(B)^2 in the ratio; the table gives the ratio as
read and corrected. The last columns give the bound with the counts clamped to
[--min-spp, --max-spp] (the pilot's floor), for each target: the Lagrange allocation with the
clamp (bisection for its scale).
"""

import argparse
import math
import os
import statistics
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from bench import EPS, gray, read_pfm  # noqa: E402


def c4(n):
    """E[s] / sigma for the sample standard deviation of n normal values."""
    return math.sqrt(2 / (n - 1)) * math.exp(math.lgamma(n / 2) - math.lgamma((n - 1) / 2))


def clamped_mean_spp(r, target, lo, hi):
    """Mean count of n_i = clamp(lam r_i, lo, hi) for the smallest lam whose relMSE
    mean(r_i^2 / n_i) is at most target (None if hi everywhere does not reach it)."""
    at = lambda lam: statistics.fmean(x * x / min(max(lam * x, lo), hi) for x in r)
    if at(1e30) > target:
        return None
    a, b = 1e-9, 1e9
    for _ in range(200):
        m = math.sqrt(a * b)
        if at(m) <= target:
            b = m
        else:
            a = m
    return statistics.fmean(min(max(b * x, lo), hi) for x in r)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("reference")
    ap.add_argument("--error")
    ap.add_argument("--reference-spp", type=int, default=2048)
    ap.add_argument("--batches", type=int, default=8)
    ap.add_argument("--min-spp", type=int, default=16)
    ap.add_argument("--max-spp", type=int, default=1024)
    ap.add_argument("--targets", default="0.15,0.1")
    ap.add_argument("--emitter-above", type=float, default=5.0)
    a = ap.parse_args()
    err = a.error or a.reference[:-4] + "-error.pfm"
    w, h, d = read_pfm(a.reference)
    _, _, e = read_pfm(err)
    y = gray(d)
    emitter = [v > a.emitter_above for v in y]
    q = []
    for i in range(w * h):
        x, yy = i % w, i // w
        near = [(u, v) for v in range(max(0, yy - 1), min(h, yy + 2))
                for u in range(max(0, x - 1), min(w, x + 2))]
        if any(emitter[v * w + u] for u, v in near):
            continue
        med = statistics.median(y[v * w + u] for u, v in near)
        var = a.reference_spp * (e[3 * i] * (abs(y[i]) + EPS)) ** 2
        q.append(var / (abs(med) + EPS) ** 2)
    r = [math.sqrt(v) for v in q]
    read = statistics.fmean(r) ** 2 / statistics.fmean(q)
    corrected = min(1.0, read / c4(a.batches) ** 2)
    print(f"{os.path.basename(a.reference)}: {len(q)} pixels; oracle / uniform samples at equal "
          f"relMSE: {read:.3f} as read, {corrected:.3f} corrected for {a.batches - 1} degrees of "
          f"freedom; mean(q) = {statistics.fmean(q):.3g}")
    for t in (float(x) for x in a.targets.split(",")):
        n_u = statistics.fmean(q) / (t * t)
        n_c = clamped_mean_spp(r, t * t, a.min_spp, a.max_spp)
        clamped = f"{n_c:.1f} spp, {n_c / n_u:.3f}" if n_c else "out of reach"
        print(f"  E = {t}: uniform {n_u:.1f} spp; oracle in [{a.min_spp}, {a.max_spp}] {clamped}")


if __name__ == "__main__":
    main()
