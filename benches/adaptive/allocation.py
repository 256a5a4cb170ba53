"""Where an adaptive render's samples go, against the best allocation, and how its estimate reads.

    python3 benches/adaptive/allocation.py REFERENCE.pfm RUN.film [--reference-spp 2048]
        [--emitter-above 5]

REFERENCE.pfm and its `-error.pfm` are a converged render and its error image, as `bench.py`
caches them; RUN.film is an adaptive render's film, written by rendering with
`--crop 0,0,W,H -o RUN.exr` (a crop render writes `RUN.exr.film` beside the image, with every
pixel's sums, sample count and error statistics). Over the pixels that bench.py compares:

- the samples: the run's mean count N, and against the converged per-sample relative variance
  q_i of the reference (as `oracle.py` reads it), the samples uniform sampling needs for the
  relMSE the run's counts n_i give if each pixel's error is q_i / n_i,
  N_u = mean(q) / mean(q / n), so that N / N_u is the run's saving in samples on that model,
  beside the oracle's mean(sqrt q)^2 / mean(q);
- per count class (the counts the run gave), the pixels' share, the measured relMSE (against
  the reference, its own estimated noise subtracted) and the estimated one (the run's σ̂_i² over
  the 3×3 median of its gray values, as the render reports it), and the ratio of the oracle's
  count at the run's mean to the run's count;
- the whole image's measured / estimated relMSE.
"""

import argparse
import math
import statistics
import struct
import sys
import os

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from bench import EPS, gray, read_pfm  # noqa: E402


def read_film(path):
    """(width, height, gray means, counts, variance of the gray mean or None) of a whole-image
    `.film` file."""
    with open(path, "rb") as f:
        b = f.read()
    if b[:8] != b"LUMFILM2":
        sys.exit(f"{path}: not a .film file")
    w, h, x0, y0, x1, y1, code = struct.unpack_from("<7I", b, 8)
    if (x0, y0, x1, y1) != (0, 0, w, h):
        sys.exit(f"{path}: window {x0},{y0},{x1},{y1} is not the whole image")
    k = 1 if code == 0 else code
    off, ys, ns, vs = 36, [], [], []
    for _ in range(w * h):
        r, g, bl = struct.unpack_from("<3d", b, off)
        (n,) = struct.unpack_from("<Q", b, off + 24)
        m = struct.unpack_from(f"<{k}d", b, off + 32)
        off += 32 + 8 * k
        s = r + g + bl
        ys.append(s / 3 / n if n else 0.0)
        ns.append(n)
        var = None
        if code == 0 and n >= 2:
            var = max(0.0, (m[0] - s * s / n) / (n - 1)) / n / 9
        elif code >= 2 and n >= code:
            qq, rr = divmod(n, code)
            means = [m[j] / (qq + (j < rr)) for j in range(code)]
            mu = statistics.fmean(means)
            var = sum((v - mu) ** 2 for v in means) / (code * (code - 1)) / 9
        vs.append(var)
    # The film is row-major from the top, a PFM from the bottom row: the PFM's order.
    flip = lambda v: [x for row in range(h - 1, -1, -1) for x in v[row * w:(row + 1) * w]]
    return w, h, flip(ys), flip(ns), flip(vs)


def median3(w, h, y, i):
    x, yy = i % w, i // w
    return statistics.median(y[v * w + u] for v in range(max(0, yy - 1), min(h, yy + 2))
                             for u in range(max(0, x - 1), min(w, x + 2)))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("reference")
    ap.add_argument("film")
    ap.add_argument("--reference-spp", type=int, default=2048)
    ap.add_argument("--emitter-above", type=float, default=5.0)
    a = ap.parse_args()
    w, h, d = read_pfm(a.reference)
    _, _, e = read_pfm(a.reference[:-4] + "-error.pfm")
    y_ref = gray(d)
    fw, fh, y, n, var = read_film(a.film)
    if (fw, fh) != (w, h):
        sys.exit(f"film {fw}x{fh} against reference {w}x{h}")
    emitter = [v > a.emitter_above for v in y_ref]
    keep = [i for i in range(w * h)
            if not any(emitter[v * w + u] for v in range(max(0, i // w - 1), min(h, i // w + 2))
                       for u in range(max(0, i % w - 1), min(w, i % w + 2)))]
    q, meas, est = {}, {}, {}
    for i in keep:
        med = median3(w, h, y_ref, i)
        q[i] = a.reference_spp * (e[3 * i] * (abs(y_ref[i]) + EPS)) ** 2 / (abs(med) + EPS) ** 2
        meas[i] = (y[i] - y_ref[i]) ** 2 / (abs(y_ref[i]) + EPS) ** 2 - e[3 * i] ** 2
        est[i] = (var[i] or 0.0) / (abs(median3(w, h, y, i)) + EPS) ** 2
    mean_n = statistics.fmean(n[i] for i in keep)
    mean_q = statistics.fmean(q.values())
    n_u = mean_q / statistics.fmean(q[i] / n[i] for i in keep)
    oracle = statistics.fmean(math.sqrt(v) for v in q.values()) ** 2 / mean_q
    lam = mean_n / statistics.fmean(math.sqrt(v) for v in q.values())
    print(f"{len(keep)} pixels, mean spp {mean_n:.1f}; samples / uniform's for the same relMSE "
          f"(error q_i / n_i): run {mean_n / n_u:.3f}, oracle {oracle:.3f}")
    print("| spp | pixels | measured relMSE | estimated | measured / estimated "
          "| oracle spp / spp (median) |")
    print("|--:|--:|--:|--:|--:|--:|")
    for c in sorted(set(n[i] for i in keep)):
        px = [i for i in keep if n[i] == c]
        m = statistics.fmean(meas[i] for i in px)
        s = statistics.fmean(est[i] for i in px)
        ratio = statistics.median(lam * math.sqrt(q[i]) / c for i in px)
        print(f"| {c} | {len(px)} | {m:.3e} | {s:.3e} | {m / s if s else float('nan'):.2f} "
              f"| {ratio:.2f} |")
    m = statistics.fmean(meas.values())
    s = statistics.fmean(est.values())
    print(f"image: measured {m:.3e}, estimated {s:.3e}, measured / estimated {m / s:.3f}")


if __name__ == "__main__":
    main()
