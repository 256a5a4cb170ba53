"""What the first-hit layers cost: the same views rendered with `--layers all` (or the sets of
`--layers`) and without, interleaved (with, without, with, without, ...), each process with
`--stats`; the ratio with/without is taken round by round, so that a machine whose speed drifts
moves both halves of a round alike. Prints, for each set, the median and the spread (min-max)
of the per-round ratios of the render's wall time, of its CPU time (the render threads' own
clocks, so time lost to other processes counts less) and of the whole views' time (render and
writes, the layers' EXR included).

    python3 benches/layers_cost.py SCENE [--cameras FILE | --orbit N] [--pairs 12] \
        [--lumiere target/release/lumiere] [--work /tmp/lumiere-layers] [--layers SET]... \
        [-- RENDER OPTIONS...]

For example, the Cornell box's own settings (area sampling, 16 light points, 16 spp) at 256x256:

    python3 benches/layers_cost.py scenes/cornell-box.toml --cameras scenes/cornell-box-views.toml \
        -- --size 256x256 --threads 2
"""

import argparse
import json
import os
import statistics
import subprocess
import sys


def run(lumiere, scene, views, extra, out, stats, layers):
    cmd = [lumiere, "render", scene] + views + ["--out-dir", out, "--stats", stats, "--quiet"]
    if layers:
        cmd += ["--layers", layers]
    subprocess.run(cmd + extra, check=True, stdout=subprocess.DEVNULL)
    with open(stats) as f:
        d = json.load(f)
    v = [x for x in d["views"] if not x["skipped"]]
    return {
        "render": sum(x["render_seconds"] for x in v),
        "render_cpu": sum(x["cpu_seconds"] or 0.0 for x in v),
        "write": sum(x["write_seconds"] for x in v),
        "views": d["seconds"]["views"],
    }


def spread(xs):
    return f"{statistics.median(xs):.4f} ({min(xs):.4f}-{max(xs):.4f})"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("scene")
    ap.add_argument("--cameras")
    ap.add_argument("--orbit", type=int)
    ap.add_argument("--pairs", type=int, default=12)
    ap.add_argument("--lumiere", default="target/release/lumiere")
    ap.add_argument("--work", default="/tmp/lumiere-layers")
    ap.add_argument("--layers", action="append",
                    help="the layers of a 'with' run (default all); given more than once, each "
                         "round renders every set after the run without layers, e.g. "
                         "--layers all --layers depth (depth alone: only the pixel-centre ray)")
    argv = sys.argv[1:]
    # Everything after "--" goes to `lumiere render` as it is.
    extra = argv[argv.index("--") + 1:] if "--" in argv else []
    a = ap.parse_args(argv[:argv.index("--")] if "--" in argv else argv)
    sets = a.layers or ["all"]
    views = ["--cameras", a.cameras] if a.cameras else ["--orbit", str(a.orbit or 4)]
    os.makedirs(a.work, exist_ok=True)
    rounds = []
    for k in range(a.pairs):
        # With, without, with, ... (with every set in turn when there are several).
        withs = []
        for i, layers in enumerate(sets):
            withs.append(run(a.lumiere, a.scene, views, extra, os.path.join(a.work, f"with{i}"),
                             os.path.join(a.work, f"with{i}.json"), layers))
            if i == 0:
                without = run(a.lumiere, a.scene, views, extra, os.path.join(a.work, "without"),
                              os.path.join(a.work, "without.json"), None)
        rounds.append((withs, without))
        w = ", ".join(f"--layers {l} {json.dumps({n: round(t, 4) for n, t in x.items()})}"
                      for l, x in zip(sets, withs))
        print(f"round {k + 1}: {w}, without {json.dumps({n: round(t, 4) for n, t in without.items()})}",
              flush=True)
    for i, layers in enumerate(sets):
        pairs = [(ws[i], o) for ws, o in rounds]
        print(f"\n{a.pairs} rounds, --layers {layers} / without per round, median (min-max):")
        for name in ["render", "render_cpu", "views"]:
            print(f"  {name:11s} ratio {spread([w[name] / o[name] for w, o in pairs])}   "
                  f"with {spread([w[name] for w, _ in pairs])} s, "
                  f"without {spread([o[name] for _, o in pairs])} s")
        print(f"  write       with {spread([w['write'] for w, _ in pairs])} s, "
              f"without {spread([o['write'] for _, o in pairs])} s")

if __name__ == "__main__":
    main()
