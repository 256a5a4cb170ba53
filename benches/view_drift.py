"""Whether many views of one process drift: renders N views (`--orbit N`, or a camera file) in
one process, R times, each with `--stats`, and prints for every run the last view's render time
over the second's and the median of the last ten views over the median of views 2-11, for the
wall time, the render threads' CPU time and the CPU time plus the seconds the threads waited for
a CPU (taken by other processes); beside them the peak resident memory after the last view over
that after the first, the minor page faults of view 1, view 2 and the median view, and the
seconds each view's threads waited.

    python3 benches/view_drift.py SCENE [--orbit 200 | --cameras FILE] [--runs 3] \
        [--lumiere target/release/lumiere] [--work /tmp/lumiere-drift] [-- RENDER OPTIONS...]

For example, 200 views of a large mesh at 128x128, 4 spp, one point light:

    python3 benches/view_drift.py big.ply --orbit 200 --runs 3 -- --point-light 3,4,5,60,60,60 \
        --size 128x128 --spp 4 --direct area --samples 1 --max-depth 1 --threads 2
"""

import argparse
import json
import os
import statistics
import subprocess
import sys


def ratios(xs):
    """The last over the second, and the median of the last ten over that of views 2-11."""
    return xs[-1] / xs[1], statistics.median(xs[-10:]) / statistics.median(xs[1:11])


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("scene")
    ap.add_argument("--orbit", type=int)
    ap.add_argument("--cameras")
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--lumiere", default="target/release/lumiere")
    ap.add_argument("--work", default="/tmp/lumiere-drift")
    argv = sys.argv[1:]
    # Everything after "--" goes to `lumiere render` as it is.
    extra = argv[argv.index("--") + 1:] if "--" in argv else []
    a = ap.parse_args(argv[:argv.index("--")] if "--" in argv else argv)
    views = ["--cameras", a.cameras] if a.cameras else ["--orbit", str(a.orbit or 200)]
    os.makedirs(a.work, exist_ok=True)
    stats = os.path.join(a.work, "stats.json")
    summary = {"wall": [], "cpu": [], "cpu+wait": []}
    for r in range(a.runs):
        cmd = [a.lumiere, "render", a.scene] + views + [
            "--out-dir", os.path.join(a.work, "out"), "--stats", stats, "--quiet"] + extra
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
        with open(stats) as f:
            d = json.load(f)
        v = [x for x in d["views"] if not x["skipped"]]
        series = {
            "wall": [x["render_seconds"] for x in v],
            "cpu": [x["cpu_seconds"] for x in v],
            "cpu+wait": [x["cpu_seconds"] + x["wait_seconds"] for x in v],
        }
        print(f"run {r + 1}: {len(v)} views, load {d['seconds']['load']:.2f} s, "
              f"build {d['seconds']['build']:.2f} s")
        for name, xs in series.items():
            last, block = ratios(xs)
            summary[name].append((last, block))
            print(f"  {name:8s} view 2 {xs[1]:.4f} s, last {xs[-1]:.4f} s: last/2 {last:.3f}; "
                  f"median of the last 10 / views 2-11 {block:.3f}")
        waits = [x["wait_seconds"] for x in v]
        faults = [x["minor_faults"] for x in v]
        print(f"  waited for a CPU: view 2 {waits[1]:.4f} s, last {waits[-1]:.4f} s, "
              f"median {statistics.median(waits):.4f} s (max {max(waits):.4f} s)")
        print(f"  minor faults: view 1 {faults[0]}, view 2 {faults[1]}, "
              f"median {statistics.median(faults)}, last {faults[-1]}")
        print(f"  peak resident bytes: view 1 {v[0]['peak_rss_bytes']}, last "
              f"{v[-1]['peak_rss_bytes']} (ratio {v[-1]['peak_rss_bytes'] / v[0]['peak_rss_bytes']:.5f})",
              flush=True)
    print(f"\n{a.runs} runs, median (min-max) over the runs:")
    for name, rs in summary.items():
        for k, label in enumerate(["last/2", "last 10/2-11"]):
            xs = [r[k] for r in rs]
            print(f"  {name:8s} {label:13s} {statistics.median(xs):.3f} "
                  f"({min(xs):.3f}-{max(xs):.3f})")


if __name__ == "__main__":
    main()
