"""Time to equal error against Mitsuba 3: relMSE per sample and per second, lumiere and Mitsuba.

    python3 benches/peers/equal_error.py [--rows direct,path] [--spp 4,16,64] [--seeds 4]
        [--mitsuba-samplers independent,ldsampler,multijitter,orthogonal,stratified]
        [--lumiere-samplers independent,sobol,zsobol] [--reference-spp direct=16384,path=8192]
        [--reference-sampler ldsampler] [--variants] [--keep-images] [--tables-only]
        [--lumiere --threads 2 --size 512 --out /tmp/lumiere-equal-error]

Rows (lumiere's Cornell box, `scenes/cornell-box.toml`):

- `direct`: lumiere `--direct mis --samples 1 --max-depth 1` (one light and one BSDF sample per
  shading point, power heuristic) against Mitsuba's `direct` integrator with `emitter_samples=1,
  bsdf_samples=1` (also the power heuristic; its 1/2 sample fractions cancel in the weights).
- `path`: lumiere `--direct mis --samples 1 --max-depth D` against Mitsuba's `path` with
  `max_depth=D+1` (Mitsuba counts the camera segment) and `rr_depth` = lumiere's
  `RR_START_DEPTH`, read from `src/integrator/fused/vertex.rs`: both then roll the roulette for the first
  time on the continuation that leaves the vertex of that index (lumiere's survival probability
  is min(1, max β), Mitsuba's min(0.95, max β)).
- `direct-area` (not in the default set): bench.py's direct row, light samples only (lumiere
  `--direct area --samples 1`, Mitsuba `bsdf_samples=0`); same integral as `direct`.

Configurations: one per Mitsuba sampler and one per lumiere sampler. lumiere's sampler is chosen
with `--sampler NAME`; a name the binary rejects is skipped with a note, and a binary without
the option runs `independent` as its default (its only one). Mitsuba's samplers round the
sample count (see mitsuba_render.py): the tables give the count actually rendered.

Protocol. Rounds = seeds. In each round every (row, spp, configuration) is rendered once, the
renderers interleaved, so load from other processes hits all alike. Timed: lumiere's
`seconds.render` from `--stats`; Mitsuba's `mi.render` + evaluation after an untimed warm-up
render in the same process (mitsuba_render.py). Every image is compared to one converged
reference per integral (direct light; path tracing), rendered once and cached in
`--reference-dir`: Mitsuba `ldsampler` (`--reference-sampler`) at `--reference-spp` samples per
pixel, as an even number of chunks of 4^k spp with distinct seeds; its noise floor (the relMSE its own variance adds to
every measurement) is estimated as relMSE(half A, half B) / 4, the halves being the mean of the
even and of the odd chunks. A converged lumiere image (`--check-spp`, two halves) checks that
the renderers converge to the same image: mean radiance difference, and the relMSE between
the two converged images less both floors (what a systematic difference adds).

relMSE is lumiere's (`src/metrics/mod.rs`, `lumiere compare --json`): the mean over all pixels
and channels of (v - ref)^2 / (|ref| + eps)^2, eps = REL_MSE_EPSILON read from that file, in
f64, nothing discarded. It is computed here with numpy from PFM files (both renderers write
PFM), and checked against `lumiere compare --json` on the first image of each configuration.

Outputs in `--out`: `table.md`, `results.csv` (one line per render), `results.json` (runs,
summaries, fits, references, commands). Per configuration and spp: mean relMSE over seeds, its
standard error, mean time; the least-squares slope of log relMSE against log spp; and the time
each configuration needs to reach each Mitsuba sampler's error at `--target-spp`, from a
least-squares fit of log relMSE against log time over its ladder. `--variants` adds, per image,
its error under other definitions (other eps, pbrt-style ref^2 + eps, the image in the
denominator, lumiere's converged image as the reference, the previous seed's image as the
reference) to results.json and a table; `--tables-only` rewrites the tables from results.json.
"""

import argparse
import datetime
import hashlib
import json
import math
import os
import re
import subprocess
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
SCENE = os.path.join(ROOT, "scenes", "cornell-box.toml")
LLVM = "/usr/lib/x86_64-linux-gnu/libLLVM.so.19.1"
MITSUBA_SAMPLERS = ["independent", "stratified", "multijitter", "orthogonal", "ldsampler"]
# The rows whose reference is the direct-light image and the path-traced image.
REF_OF_ROW = {"direct": "direct", "direct-area": "direct", "path": "path"}


def source_constant(rel_path, name):
    """A numeric `const NAME: T = VALUE;` from lumiere's source, so no figure is copied here."""
    text = open(os.path.join(ROOT, rel_path)).read()
    m = re.search(r"const\s+" + name + r"\s*:\s*\w+\s*=\s*([0-9.eE+-]+)\s*;", text)
    if not m:
        sys.exit(f"cannot find const {name} in {rel_path}")
    return float(m.group(1))


EPS = source_constant("src/metrics/mod.rs", "REL_MSE_EPSILON")
RR_START = int(source_constant("src/integrator/fused/vertex.rs", "RR_START_DEPTH"))


# ---------------------------------------------------------------- images and the metric

def read_pfm(path):
    """A colour PFM as an (h, w, 3) float64 array, top row first."""
    with open(path, "rb") as f:
        if f.readline().strip() != b"PF":
            sys.exit(f"{path}: not a colour PFM")
        w, h = map(int, f.readline().split())
        scale = float(f.readline())
        data = np.frombuffer(f.read(w * h * 12), dtype="<f4" if scale < 0 else ">f4")
    return data.reshape(h, w, 3)[::-1].astype(np.float64)


def write_pfm(path, img):
    h, w, _ = img.shape
    tmp = path + ".tmp"
    with open(tmp, "wb") as f:
        f.write(f"PF\n{w} {h}\n-1\n".encode())
        f.write(np.ascontiguousarray(img[::-1], dtype="<f4").tobytes())
    os.replace(tmp, path)


def variants(img, ref, other_ref):
    """Other error definitions of the same image, to tell what makes figures measured elsewhere
    differ from this bench's: other eps, pbrt-style ref^2 + eps, the two images swapped (the
    test image in the denominator), and lumiere's converged image as the reference."""
    d2 = (img - ref) ** 2
    return {
        "eps=0.001": float(np.mean(d2 / (np.abs(ref) + 0.001) ** 2)),
        "eps=0.1": float(np.mean(d2 / (np.abs(ref) + 0.1) ** 2)),
        "ref^2+0.01": float(np.mean(d2 / (ref * ref + 0.01))),
        "swapped": float(np.mean(d2 / (np.abs(img) + EPS) ** 2)),
        "vs lumiere reference": rel_mse(img, other_ref),
    }


def rel_mse(img, ref, denom=None):
    """lumiere's relMSE: mean over pixels and channels of (v - ref)^2 / (|d| + eps)^2, with d the
    reference itself unless `denom` is given (the floor estimate uses the full reference)."""
    d = np.abs(ref if denom is None else denom) + EPS
    return float(np.mean((img - ref) ** 2 / (d * d)))


# ---------------------------------------------------------------- running the renderers

def run(cmd, env=None):
    p = subprocess.run(cmd, capture_output=True, text=True, env=env)
    if p.returncode != 0:
        sys.exit(f"failed ({p.returncode}): {' '.join(cmd)}\n{p.stderr[-2000:]}")
    return p.stdout


class Lumiere:
    def __init__(self, binary, threads, size):
        self.bin, self.threads, self.size = binary, str(threads), f"{size}x{size}"

    def probe(self, sampler, tmp):
        """(args to pass, note): [] with a note for a binary without --sampler (independent
        only), None when the binary refuses this sampler."""
        out = os.path.join(tmp, "probe.pfm")
        base = [self.bin, "render", SCENE, "--size", "8x8", "--spp", "1", "--threads", "1",
                "--quiet", "-o", out]
        p = subprocess.run(base + ["--sampler", sampler], capture_output=True, text=True)
        if p.returncode == 0:
            return ["--sampler", sampler], None
        err = p.stderr.strip().splitlines()
        first = err[0] if err else f"exit {p.returncode}"
        no_flag = "--sampler" in p.stderr and "unexpected argument" in p.stderr
        if no_flag and sampler == "independent":
            return [], ("this lumiere has no --sampler option: `independent` is its default "
                        "(and only) sampling, run without the option")
        if no_flag:
            return None, f"this lumiere has no --sampler option: {sampler} skipped"
        return None, f"lumiere rejects --sampler {sampler}: {first}"

    def cmd(self, row_args, sampler_args, spp, seed, out, stats):
        return [self.bin, "render", SCENE, *row_args, *sampler_args, "--spp", str(spp),
                "--seed", str(seed), "--size", self.size, "--threads", self.threads,
                "--quiet", "--stats", stats, "-o", out]

    def render(self, row_args, sampler_args, spp, seed, out):
        stats = out + ".json"
        cmd = self.cmd(row_args, sampler_args, spp, seed, out, stats)
        run(cmd)
        s = json.load(open(stats))
        os.remove(stats)
        return {"seconds": s["seconds"]["render"], "spp": spp, "cmd": cmd}


class Mitsuba:
    def __init__(self, threads, size, variant):
        self.threads, self.size, self.variant = str(threads), str(size), variant
        self.env = dict(os.environ,
                        DRJIT_LIBLLVM_PATH=os.environ.get("DRJIT_LIBLLVM_PATH", LLVM))

    def cmd(self, row_args, sampler, spp, seed, out, warmup=True, per_pass=None):
        c = [sys.executable, os.path.join(HERE, "mitsuba_render.py"), SCENE, "--variant",
             self.variant, *row_args, "--sampler", sampler, "--spp", str(spp), "--seed",
             str(seed), "--size", self.size, "--threads", self.threads, "--out", out]
        if warmup:
            c.append("--warmup")
        if per_pass:
            c += ["--samples-per-pass", str(per_pass)]
        return c

    def render(self, row_args, sampler, spp, seed, out, warmup=True, per_pass=None):
        cmd = self.cmd(row_args, sampler, spp, seed, out, warmup, per_pass)
        # The JSON line may follow a warning's colour reset on the same line.
        last = run(cmd, self.env).strip().splitlines()[-1]
        r = json.loads(last[last.index("{"):])
        return {"seconds": r["render"], "spp": r["spp"], "cmd": cmd}

    def version(self):
        out = run([sys.executable, "-c", "import mitsuba; print(mitsuba.__version__)"], self.env)
        return out.strip()


def row_settings(depth):
    """Per row: (lumiere args, mitsuba_render.py args, description)."""
    return {
        "direct": (["--direct", "mis", "--samples", "1", "--max-depth", "1"],
                   ["--integrator", "direct", "--emitter-samples", "1", "--bsdf-samples", "1"],
                   "Direct light, 1 light + 1 BSDF sample, MIS (power heuristic)"),
        "direct-area": (["--direct", "area", "--samples", "1", "--max-depth", "1"],
                        ["--integrator", "direct", "--emitter-samples", "1",
                         "--bsdf-samples", "0"],
                        "Direct light, 1 light sample (bench.py's row)"),
        "path": (["--direct", "mis", "--samples", "1", "--max-depth", str(depth)],
                 ["--integrator", "path", "--max-depth", str(depth + 1), "--rr-depth",
                  str(RR_START)],
                 f"Path tracing, depth {depth} (Mitsuba max_depth {depth + 1}, "
                 f"rr_depth {RR_START})"),
    }


# ---------------------------------------------------------------- references

def scene_hash():
    h = hashlib.sha256()
    for name in ("cornell-box.toml", "cornell-box.obj", "cornell-box.mtl"):
        p = os.path.join(ROOT, "scenes", name)
        if os.path.exists(p):
            h.update(open(p, "rb").read())
    return h.hexdigest()[:16]


def chunking(total):
    """Chunks of 4^k spp (what ldsampler renders exactly), an even number of them."""
    if total < 8 or total & (total - 1):
        sys.exit(f"--reference-spp {total}: give a power of two >= 8")
    chunk = 1
    while chunk * 4 <= total // 2:
        chunk *= 4
    return chunk, total // chunk


def halves_reference(name, tag, render_chunk, chunk, count, meta):
    """Renders (or loads from cache) `count` chunks; writes <name>.pfm, -a.pfm, -b.pfm and
    <name>.json. `render_chunk(seed, out)` renders one chunk."""
    meta_path = name + ".json"
    if os.path.exists(meta_path) and all(os.path.exists(name + s + ".pfm")
                                         for s in ("", "-a", "-b")):
        old = json.load(open(meta_path))
        if old.get("key") == meta:
            print(f"reference {tag}: cached ({meta_path})", file=sys.stderr)
            return old
    t0 = time.perf_counter()
    sums = [None, None]
    for k in range(count):
        out = f"{name}-chunk{k}.pfm"
        render_chunk(1000 + k, out)
        img = read_pfm(out)
        os.remove(out)
        sums[k % 2] = img if sums[k % 2] is None else sums[k % 2] + img
        print(f"reference {tag}: chunk {k + 1}/{count} ({time.perf_counter() - t0:.0f} s)",
              file=sys.stderr)
    a, b = sums[0] / (count // 2), sums[1] / (count // 2)
    write_pfm(name + "-a.pfm", a)
    write_pfm(name + "-b.pfm", b)
    write_pfm(name + ".pfm", (a + b) / 2)
    info = {"key": meta, "seconds": time.perf_counter() - t0, "chunks": count,
            "chunk_spp": chunk, "seeds": list(range(1000, 1000 + count))}
    json.dump(info, open(meta_path, "w"), indent=1)
    return info


def references(a, rows, lum, mit, depth):
    """Per reference integral: the Mitsuba reference, its floor, and the lumiere check."""
    rs = a.reference_sampler
    os.makedirs(a.reference_dir, exist_ok=True)
    settings = row_settings(depth)
    out = {}
    for ref in sorted({REF_OF_ROW[r] for r in rows}):
        row = "direct" if ref == "direct" else "path"
        l_args, m_args, _ = settings[row]
        total = a.reference_spp[ref]
        chunk, count = chunking(total)
        name = os.path.join(a.reference_dir, f"mitsuba-{rs}-{ref}-{a.size}-{total}")
        key = {"renderer": f"mitsuba {rs}", "args": m_args, "spp": total, "size": a.size,
               "scene": scene_hash(), "mitsuba": mit.version()}
        cmd_example = mit.cmd(m_args, rs, chunk, 1000, name + "-chunk0.pfm",
                              warmup=False, per_pass=min(chunk, 64))
        minfo = halves_reference(
            name, f"{ref} Mitsuba {rs} {total} spp",
            lambda seed, o: mit.render(m_args, rs, chunk, seed, o, warmup=False,
                                       per_pass=min(chunk, 64)),
            chunk, count, key)
        # lumiere's converged image: two halves with distinct seeds.
        ltotal = a.check_spp[ref]
        lname = os.path.join(a.reference_dir, f"lumiere-{ref}-{a.size}-{ltotal}")
        lkey = {"renderer": "lumiere", "args": l_args, "spp": ltotal, "size": a.size,
                "scene": scene_hash(), "binary": file_id(a.lumiere)}
        lcmd_example = lum.cmd(l_args, [], ltotal // 2, 1000, lname + "-chunk0.pfm",
                               "STATS.json")
        linfo = halves_reference(
            lname, f"{ref} lumiere {ltotal} spp",
            lambda seed, o: lum.render(l_args, [], ltotal // 2, seed, o),
            ltotal // 2, 2, lkey)
        m, ma, mb = (read_pfm(name + s + ".pfm") for s in ("", "-a", "-b"))
        l, la, lb = (read_pfm(lname + s + ".pfm") for s in ("", "-a", "-b"))
        floor_m = rel_mse(ma, mb, denom=m) / 4
        floor_l = rel_mse(la, lb, denom=m) / 4
        between = rel_mse(l, m)
        out[ref] = {
            "path": name + ".pfm",
            "mitsuba": {"sampler": rs, "spp": total, "chunk_spp": chunk, "chunks": count,
                        "seconds": minfo["seconds"], "floor": floor_m,
                        "mean": float(m.mean()),
                        "mean_halves": [float(ma.mean()), float(mb.mean())],
                        "command_per_chunk": " ".join(cmd_example)},
            "lumiere": {"image": lname + ".pfm", "spp": ltotal, "seconds": linfo["seconds"],
                        "floor": floor_l,
                        "mean": float(l.mean()),
                        "mean_halves": [float(la.mean()), float(lb.mean())],
                        "command_per_half": " ".join(lcmd_example)},
            "mean_difference": float(l.mean() / m.mean() - 1),
            "relmse_between": between,
            "relmse_systematic": between - floor_m - floor_l,
        }
    return out


def file_id(path):
    st = os.stat(path)
    return f"{st.st_size}-{int(st.st_mtime)}"


# ---------------------------------------------------------------- fits and summaries

def lsq(xs, ys):
    """Least-squares line y = a + b x: (a, b)."""
    n = len(xs)
    mx, my = sum(xs) / n, sum(ys) / n
    sxx = sum((x - mx) ** 2 for x in xs)
    if n < 2 or sxx == 0:
        return None
    b = sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sxx
    return my - b * mx, b


def summarize(runs):
    groups = {}
    for r in runs:
        groups.setdefault((r["row"], r["config"], r["spp_requested"]), []).append(r)
    summ = {}
    for (row, cfg, spp), rs in groups.items():
        e = [r["relmse"] for r in rs]
        t = [r["seconds"] for r in rs]
        n = len(e)
        m = sum(e) / n
        se = (math.sqrt(sum((x - m) ** 2 for x in e) / (n - 1) / n) if n > 1 else float("nan"))
        srt = sorted(e)
        med = (srt[(n - 1) // 2] + srt[n // 2]) / 2
        summ.setdefault(row, {}).setdefault(cfg, {})[spp] = {
            "spp": rs[0]["spp"], "n": n, "relmse": m, "relmse_se": se, "relmse_median": med,
            "relmse_min": srt[0], "relmse_max": srt[-1],
            "seconds": sum(t) / n, "seconds_min": min(t), "seconds_max": max(t)}
    return summ


def fits(summ, target_spp, mitsuba_cfgs):
    out = {}
    for row, cfgs in summ.items():
        out[row] = {}
        targets = {c: cfgs[c][target_spp] for c in mitsuba_cfgs
                   if c in cfgs and target_spp in cfgs[c]}
        for cfg, ladder in cfgs.items():
            pts = [ladder[s] for s in sorted(ladder)]
            es = [p["relmse"] for p in pts]
            f_spp = lsq([math.log(p["spp"]) for p in pts], [math.log(e) for e in es])
            f_t = lsq([math.log(p["seconds"]) for p in pts], [math.log(e) for e in es])
            tte = {}
            for tc, tgt in targets.items():
                if f_t is None or f_t[1] >= 0:
                    continue
                t = math.exp((math.log(tgt["relmse"]) - f_t[0]) / f_t[1])
                tte[tc] = {"target_relmse": tgt["relmse"], "seconds": t,
                           "over_target_time": t / tgt["seconds"],
                           "extrapolated": not (min(es) <= tgt["relmse"] <= max(es))}
            out[row][cfg] = {"slope_spp": f_spp[1] if f_spp else None,
                             "slope_time": f_t[1] if f_t else None,
                             "time_to_error": tte}
    return out


def fmt(x, d=3):
    return "–" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.{d}g}"


def tables(a, summ, fit, refs, notes, titles, order, mitsuba_cfgs):
    L = []
    for row, cfgs in summ.items():
        L.append(f"### {titles[row]}\n")
        best = [c for c in ("Mitsuba ldsampler", "Mitsuba independent") if c in cfgs]
        if best:
            pts = cfgs[best[0]]
            L.append(f"To beat at equal spp ({best[0]}, mean over seeds, median in "
                     "brackets): " + ", ".join(
                         f"{s} spp {pts[s]['relmse']:.3e} ({pts[s]['relmse_median']:.3e})"
                         for s in sorted(pts)) + ".\n")
        spps = sorted({s for c in cfgs.values() for s in c})
        L.append("| configuration | " + " | ".join(f"{s} spp: relMSE ± s.e. (time s)"
                                                  for s in spps)
                 + " | slope vs spp | slope vs time |")
        L.append("|---|" + "---|" * len(spps) + "---|---|")
        for cfg in [c for c in order if c in cfgs]:
            cells = []
            for s in spps:
                p = cfgs[cfg].get(s)
                if p is None:
                    cells.append("–")
                    continue
                eff = "" if p["spp"] == s else f" [{p['spp']} spp]"
                cells.append(f"{p['relmse']:.3e} ± {p['relmse_se']:.1e} "
                             f"({p['seconds']:.3f}){eff}")
            f = fit[row][cfg]
            L.append(f"| {cfg} | " + " | ".join(cells)
                     + f" | {fmt(f['slope_spp'])} | {fmt(f['slope_time'])} |")
        L.append("")
        tcs = [c for c in mitsuba_cfgs if any(c in fit[row][x]["time_to_error"]
                                               for x in fit[row])]
        if tcs:
            L.append(f"Time to reach each Mitsuba sampler's {a.target_spp}-spp relMSE "
                     "(log-log fit of relMSE against time; × = that time over the Mitsuba "
                     "configuration's own; * = extrapolated beyond the ladder):\n")
            L.append("| configuration | " + " | ".join(
                f"to {c} ({cfgs[c][a.target_spp]['relmse']:.3e}, "
                f"{cfgs[c][a.target_spp]['seconds']:.3f} s)" for c in tcs) + " |")
            L.append("|---|" + "---|" * len(tcs))
            for cfg in [c for c in order if c in cfgs]:
                cells = []
                for tc in tcs:
                    t = fit[row][cfg]["time_to_error"].get(tc)
                    cells.append("–" if t is None else
                                 f"{t['seconds']:.3g} s ({t['over_target_time']:.2f}×)"
                                 + ("*" if t["extrapolated"] else ""))
                L.append(f"| {cfg} | " + " | ".join(cells) + " |")
            L.append("")
    L.append("### References\n")
    L.append("| integral | Mitsuba reference: sampler, spp (s) | its floor | lumiere spp (s) | its floor "
             "| mean Mitsuba | mean lumiere | difference | relMSE between | systematic |")
    L.append("|---|---|---|---|---|---|---|---|---|---|")
    for ref, r in refs.items():
        m, l = r["mitsuba"], r["lumiere"]
        L.append(f"| {ref} | {m.get('sampler', 'ldsampler')}, {m['spp']} ({m['seconds']:.0f}) | {m['floor']:.2e} | "
                 f"{l['spp']} ({l['seconds']:.0f}) | {l['floor']:.2e} | {m['mean']:.5f} | "
                 f"{l['mean']:.5f} | {r['mean_difference']:+.3%} | "
                 f"{r['relmse_between']:.2e} | {r['relmse_systematic']:.1e} |")
    L.append("")
    if notes:
        L.append("Notes:\n")
        L.extend(f"- {n}" for n in notes)
        L.append("")
    return "\n".join(L)


# ---------------------------------------------------------------- main

def parse_refspp(s, default):
    out = dict(default)
    for part in s.split(","):
        if part:
            k, v = part.split("=")
            out[k] = int(v)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--rows", default="direct,path", help="direct,path,direct-area")
    ap.add_argument("--spp", default="4,16,64", help="the ladder, e.g. 4,16,64,256")
    ap.add_argument("--seeds", type=int, default=4, help="rounds; seeds 0..N-1")
    ap.add_argument("--mitsuba-samplers", default="independent,ldsampler,multijitter,"
                    "orthogonal,stratified")
    ap.add_argument("--lumiere-samplers", default="independent,sobol,zsobol")
    ap.add_argument("--reference-spp", default="",
                    help="e.g. direct=16384,path=8192 (powers of two; Mitsuba ldsampler)")
    ap.add_argument("--reference-sampler", default="ldsampler",
                    choices=["ldsampler", "independent", "stratified", "multijitter"],
                    help="Mitsuba's sampler for the reference")
    ap.add_argument("--check-spp", default="",
                    help="lumiere's converged image, e.g. direct=4096,path=1024")
    ap.add_argument("--reference-dir", help="cache of the references (default OUT/reference)")
    ap.add_argument("--target-spp", type=int, default=64)
    ap.add_argument("--depth", type=int, default=5, help="lumiere --max-depth of the path row")
    ap.add_argument("--lumiere", default=os.path.join(ROOT, "target", "release", "lumiere"))
    ap.add_argument("--variant", default="llvm_ad_rgb")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--size", type=int, default=512)
    ap.add_argument("--keep-images", action="store_true")
    ap.add_argument("--variants", action="store_true",
                    help="also record each image's error under other definitions (results.json)")
    ap.add_argument("--out", default="/tmp/lumiere-equal-error")
    ap.add_argument("--tables-only", action="store_true",
                    help="rewrite table.md and results.csv from OUT/results.json, render nothing")
    a = ap.parse_args()
    if a.tables_only:
        return tables_only(a)
    a.reference_spp = parse_refspp(a.reference_spp, {"direct": 16384, "path": 8192})
    a.check_spp = parse_refspp(a.check_spp, {k: v // 4 for k, v in a.reference_spp.items()})
    a.reference_dir = a.reference_dir or os.path.join(a.out, "reference")
    rows = a.rows.split(",")
    for r in rows:
        if r not in REF_OF_ROW:
            sys.exit(f"--rows: unknown row {r}")
    ladder = [int(s) for s in a.spp.split(",")]
    img_dir = os.path.join(a.out, "images")
    os.makedirs(img_dir, exist_ok=True)
    lum = Lumiere(a.lumiere, a.threads, a.size)
    mit = Mitsuba(a.threads, a.size, a.variant)
    settings = row_settings(a.depth)
    titles = {r: settings[r][2] for r in rows}
    notes = []
    load0 = os.getloadavg()
    started = datetime.datetime.now().isoformat(timespec="seconds")

    # The configurations, renderers interleaved.
    msamplers = [s for s in a.mitsuba_samplers.split(",") if s]
    for s in msamplers:
        if s not in MITSUBA_SAMPLERS:
            sys.exit(f"--mitsuba-samplers: unknown {s}")
    lsamplers = []
    for s in [s for s in a.lumiere_samplers.split(",") if s]:
        args, note = lum.probe(s, img_dir)
        if note:
            notes.append(note)
            print(note, file=sys.stderr)
        if args is not None:
            lsamplers.append((s, args))
    mcfgs = [(f"Mitsuba {s}", "mitsuba", s) for s in msamplers]
    lcfgs = [(f"lumiere {s}", "lumiere", (s, args)) for s, args in lsamplers]
    order = []
    for i in range(max(len(mcfgs), len(lcfgs))):
        order += mcfgs[i:i + 1] + lcfgs[i:i + 1]
    names = [c[0] for c in order]
    mitsuba_names = [c[0] for c in mcfgs]

    refs = references(a, rows, lum, mit, a.depth)
    ref_img = {k: read_pfm(v["path"]) for k, v in refs.items()}
    lum_ref = {k: read_pfm(v["lumiere"]["image"]) for k, v in refs.items()}

    runs, checked, commands, previous = [], set(), {}, {}
    t_bench = time.perf_counter()
    for seed in range(a.seeds):
        for row in rows:
            l_args, m_args, _ = settings[row]
            ref = ref_img[REF_OF_ROW[row]]
            for spp in ladder:
                for name, kind, spec in order:
                    tag = re.sub(r"[^a-z0-9]+", "-", f"{row} {name} {spp} {seed}".lower())
                    out = os.path.join(img_dir, tag + ".pfm")
                    per_pass = 64 if spp > 64 else None
                    if kind == "mitsuba":
                        r = mit.render(m_args, spec, spp, seed, out, per_pass=per_pass)
                    else:
                        r = lum.render(l_args, spec[1], spp, seed, out)
                    img = read_pfm(out)
                    e = rel_mse(img, ref)
                    key = (row, name)
                    commands.setdefault(f"{row} / {name}", " ".join(r["cmd"]))
                    if key not in checked:
                        # The same number from lumiere's own compare (EXR/PFM readers, f64).
                        j = json.loads(run([a.lumiere, "compare", out,
                                            refs[REF_OF_ROW[row]]["path"], "--json"]))
                        checked.add(key)
                        runs_check = {"numpy": e, "lumiere_compare": j["rel_mse"]}
                    else:
                        runs_check = None
                    if not a.keep_images:
                        os.remove(out)
                    run_rec = {"row": row, "config": name, "renderer": kind,
                               "sampler": spec if kind == "mitsuba" else spec[0],
                               "spp_requested": spp, "spp": r["spp"], "seed": seed,
                               "seconds": r["seconds"], "relmse": e,
                               "mean": float(img.mean())}
                    if runs_check:
                        run_rec["check"] = runs_check
                    if a.variants:
                        v = variants(img, ref, lum_ref[REF_OF_ROW[row]])
                        # Against the previous seed's image of the same configuration (a
                        # reference as noisy as the image), denominators from the reference.
                        prev = previous.get((row, name, spp))
                        if prev is not None:
                            v["vs previous seed"] = rel_mse(img, prev, denom=ref)
                        previous[(row, name, spp)] = img
                        run_rec["variants"] = v
                    runs.append(run_rec)
                    print(f"seed {seed} {row} {spp:>4} spp {name:<22} {r['seconds']:8.3f} s "
                          f"relMSE {e:.4e}", file=sys.stderr)
        print(f"round {seed + 1}/{a.seeds} done ({time.perf_counter() - t_bench:.0f} s)",
              file=sys.stderr)
        write_outputs(a, runs, refs, notes, titles, names, mitsuba_names, commands, load0,
                      started, rows, ladder)
    write_outputs(a, runs, refs, notes, titles, names, mitsuba_names, commands, load0,
                  started, rows, ladder, final=True)


def variants_table(runs, names):
    """Mean over seeds of each other error definition (`--variants`), beside this bench's."""
    vr = [r for r in runs if "variants" in r]
    if not vr:
        return ""
    keys = []
    for r in vr:
        keys += [k for k in r["variants"] if k not in keys]
    groups = {}
    for r in vr:
        groups.setdefault((r["row"], r["config"], r["spp_requested"]), []).append(r)
    L = ["\n### The same images under other error definitions (means over seeds; image means "
         "in results.json)\n",
         "| row | configuration | spp | relMSE (this bench) | " + " | ".join(keys) + " |",
         "|---|---|---|---|" + "---|" * len(keys)]
    rank = {n: i for i, n in enumerate(names)}

    def cell(xs):
        return f"{sum(xs) / len(xs):.3e}" if xs else "–"

    for (row, cfg, spp), rs in sorted(groups.items(),
                                      key=lambda kv: (kv[0][0], kv[0][2], rank[kv[0][1]])):
        L.append(f"| {row} | {cfg} | {spp} | {cell([r['relmse'] for r in rs])} | "
                 + " | ".join(cell([r["variants"][k] for r in rs if k in r["variants"]])
                              for k in keys)
                 + " |")
    return "\n".join(L) + "\n"


def tables_only(a):
    j = json.load(open(os.path.join(a.out, "results.json")))
    runs = j["runs"]
    for k, v in j["args"].items():
        if k not in ("out", "tables_only"):
            setattr(a, k, v)
    seen, names, mitsuba_names = set(), [], []
    for r in runs:
        if r["config"] not in seen:
            seen.add(r["config"])
            names.append(r["config"])
            if r["renderer"] == "mitsuba":
                mitsuba_names.append(r["config"])
    depth = j["args"]["depth"]
    titles = {r: row_settings(depth)[r][2] for r in j["rows"]}
    # The notes computed at write time (the compare check, seeds, load) are recomputed.
    notes = [n for n in j["notes"] if not n.startswith(("relMSE eps", "{"))
             and " seeds per point" not in n]
    load, load_end = j.get("load_start"), j.get("load_end")
    if load is None:  # results.json written before the loads were kept: read them off the note
        m = [re.search(r"load average ([0-9.]+) at the start, ([0-9.]+) at the end", n)
             for n in j["notes"]]
        m = [x for x in m if x]
        load = [float(m[0].group(1))] if m else [float("nan")]
        load_end = float(m[0].group(2)) if m else float("nan")
    write_outputs(a, runs, j["references"], notes, titles, names, mitsuba_names,
                  j["commands"], load, j["started"], j["rows"], j["ladder"], final=True,
                  load_end=load_end)


def write_outputs(a, runs, refs, notes, titles, names, mitsuba_names, commands, load0,
                  started, rows, ladder, final=False, load_end=None):
    summ = summarize(runs)
    fit = fits(summ, a.target_spp, mitsuba_names)
    checks = [r["check"] for r in runs if "check" in r]
    worst = max((abs(c["numpy"] / c["lumiere_compare"] - 1) for c in checks), default=0.0)
    load_end = load_end if load_end is not None else os.getloadavg()[0]
    allnotes = notes + [
        f"relMSE eps = {EPS} (REL_MSE_EPSILON); numpy against `lumiere compare --json` on "
        f"{len(checks)} images: largest relative difference {worst:.1e}.",
        f"{len({r['seed'] for r in runs})} seeds per point; load average "
        f"{load0[0]:.2f} at the start, {load_end:.2f} at the end.",
    ]
    md = tables(a, summ, fit, refs, allnotes, titles, names, mitsuba_names)
    md += variants_table(runs, names)
    md += "\nCommands (one of each; seeds and spp vary):\n\n" + "\n".join(
        f"    {c}" for c in commands.values()) + "\n"
    if final:
        print(md)
    with open(os.path.join(a.out, "table.md"), "w") as f:
        f.write(md)
    with open(os.path.join(a.out, "results.csv"), "w") as f:
        f.write("row,config,renderer,sampler,spp_requested,spp,seed,seconds,relmse\n")
        for r in runs:
            f.write(f"{r['row']},{r['config']},{r['renderer']},{r['sampler']},"
                    f"{r['spp_requested']},{r['spp']},{r['seed']},{r['seconds']!r},"
                    f"{r['relmse']!r}\n")
    with open(os.path.join(a.out, "results.json"), "w") as f:
        json.dump({"started": started, "args": vars(a), "rows": rows, "ladder": ladder,
                   "relmse_eps": EPS, "rr_start_depth": RR_START, "notes": allnotes,
                   "load_start": list(load0), "load_end": load_end,
                   "references": refs, "summary": summ, "fits": fit, "commands": commands,
                   "runs": runs}, f, indent=1)


if __name__ == "__main__":
    main()
