"""The fused path loop against the staged one on the peer rows of benches/peers/bench.py, in one run.

    python3 benches/loops.py [--rounds 5] [--lumiere target/release/lumiere] [--lumiere-args "--embree-robust off"]

Rows (512x512, 64 spp, 2 threads, as benches/peers/bench.py runs them): direct light (area, one
light sample, depth 1), MIS path tracing to depth 5, and the point-light Cornell box of Embree's
tutorial to path length 5 without Russian roulette. Each round renders every row with both loops,
interleaved (staged, fused, then fused, staged in the next round), and takes the pair's ratio
fused/staged of lumiere's own render seconds (its --stats JSON). Printed per row: the median of
the pair ratios with their min and max, and each loop's median seconds. Also checks that the two
images agree (lumiere compare: relMSE) and that the ray counters are equal.
"""

import argparse
import json
import os
import shlex
import statistics
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, os.path.join(HERE, "peers"))
from bench import lumiere_rows  # noqa: E402  (the peer bench's rows, the same arguments)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--lumiere", default=os.path.join(ROOT, "target", "release", "lumiere"))
    ap.add_argument("--lumiere-args", default="")
    ap.add_argument("--spp", type=int, default=64)
    ap.add_argument("--size", type=int, default=512)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--only", help="comma-separated subset of direct,path,embree")
    a = ap.parse_args()
    row_args = lumiere_rows()
    rows = a.only.split(",") if a.only else list(row_args)
    out = tempfile.mkdtemp(prefix="lumiere-loops-")
    extra = shlex.split(a.lumiere_args)

    def render(row, loop):
        img = os.path.join(out, f"{row}-{loop}.exr")
        st = os.path.join(out, f"{row}-{loop}.json")
        cmd = [a.lumiere, "render", *row_args[row], "--spp", str(a.spp), "--size",
               f"{a.size}x{a.size}", "--threads", str(a.threads), "--quiet", "--loop", loop,
               "--stats", st, "--out", img, *extra]
        subprocess.run(cmd, check=True)
        with open(st) as f:
            s = json.load(f)
        assert s["path_loop"]["used"] == loop, s["path_loop"]
        return s["seconds"]["render"], s["counters"], img

    times = {r: {"staged": [], "fused": []} for r in rows}
    counters = {}
    for k in range(a.rounds):
        for row in rows:
            order = ("staged", "fused") if k % 2 == 0 else ("fused", "staged")
            for loop in order:
                t, c, _ = render(row, loop)
                times[row][loop].append(t)
                counters.setdefault(row, {})[loop] = c
    print(f"{a.size}x{a.size}, {a.spp} spp, {a.threads} threads, {a.rounds} rounds, "
          f"args: {a.lumiere_args or '(default)'}")
    print(f"{'row':8} {'fused/staged median [min, max]':34} {'staged s':>9} {'fused s':>9} "
          f"{'relMSE':>9} counters")
    for row in rows:
        ratios = [f / s for f, s in zip(times[row]["fused"], times[row]["staged"])]
        cmp = subprocess.run([a.lumiere, "compare", os.path.join(out, f"{row}-fused.exr"),
                              os.path.join(out, f"{row}-staged.exr"), "--json"],
                             check=True, capture_output=True, text=True)
        rel = json.loads(cmp.stdout)["rel_mse"]
        same = counters[row]["fused"] == counters[row]["staged"]
        print(f"{row:8} {statistics.median(ratios):6.3f} [{min(ratios):.3f}, {max(ratios):.3f}]"
              f"{'':19} {statistics.median(times[row]['staged']):9.3f} "
              f"{statistics.median(times[row]['fused']):9.3f} {rel:9.1e} "
              f"{'equal' if same else 'DIFFER'}")


if __name__ == "__main__":
    sys.exit(main())
