#!/usr/bin/env python3
"""Where the path loop's own instructions go, by source function and by call site.

The path loop is one function per lane width (everything it calls is inlined), so a profiler
that reports functions gives one line for it. This script counts each of its instructions'
executions with callgrind (`--dump-instr=yes`), asks `addr2line -i` for each instruction's chain
of inlined frames, and sums the counts by

- the innermost frame in the renderer's source outside the lane types (`src/simd/`): the
  function whose code the instruction implements (a lane `+` inside `SphericalTriangle::direction`
  counts for `direction`);
- the call site in `vertex::paths` or `Vertex::direct` the instruction sits under: the stage
  of the loop (shading set-up, light sample, BSDF sample, ...).

It also counts, per function, the executions of scalar float arithmetic (`vaddss` and the like)
and of instructions that address the stack frame (spills and reloads).

    python3 benches/loop_profile.py target/release/lumiere -- render scenes/cornell-box.toml \\
        --direct mis --samples 1 --max-depth 5 --embree-robust off --size 64x64 --spp 8 \\
        --threads 1 --quiet -o /tmp/p.pfm

The figures are per camera sample (the image's pixels times `--spp`, read from the arguments).
Needs valgrind, binutils (objdump, addr2line) and a binary with line tables (the release
profile has them). Under valgrind the AVX2 copy of the loop runs (8 lanes).
"""

import argparse
import collections
import re
import subprocess
import sys
import tempfile


def loop_function(binary):
    """The largest AVX2 copy of the loop: (start, end) addresses and {address: instruction}."""
    dis = subprocess.run(["objdump", "-d", "--no-show-raw-insn", binary],
                         capture_output=True, text=True, check=True).stdout
    best = None
    for block in dis.split("\n\n"):
        lines = block.strip().split("\n")
        if not lines or "v32V3" not in lines[0] or "imp_fastcall" not in lines[0]:
            continue
        if best is None or len(lines) > len(best):
            best = lines
    if best is None:
        sys.exit("no AVX2 lane kernel (pulp::x86::v3::V3::vectorize) in " + binary)
    ins = {}
    for line in best[1:]:
        m = re.match(r"\s*([0-9a-f]+):\s+(.*)", line)
        if m:
            ins[int(m.group(1), 16)] = m.group(2)
    return ins


def self_costs(out_file):
    """{address: executions} of every instruction, calls' inclusive costs left out."""
    cost = collections.Counter()
    skip = False
    with open(out_file) as f:
        for line in f:
            if line.startswith("calls="):
                skip = True
                continue
            if line.startswith("0x"):
                if skip:
                    skip = False
                    continue
                p = line.split()
                if len(p) >= 3:
                    cost[int(p[0], 16)] += int(p[2])
    return cost


def frames(binary, addresses):
    """{address: [(function, location), ...]} innermost first, from addr2line -i."""
    text = "\n".join(hex(a) for a in addresses) + "\n"
    out = subprocess.run(["addr2line", "-e", binary, "-i", "-f", "-C", "-a"], input=text,
                         capture_output=True, text=True, check=True).stdout
    chains, cur = {}, None
    lines = out.split("\n")
    i = 0
    while i < len(lines):
        line = lines[i]
        if line.startswith("0x"):
            cur = chains.setdefault(int(line, 16), [])
            i += 1
            continue
        if cur is not None and i + 1 < len(lines):
            cur.append((line, lines[i + 1]))
        i += 2
    return chains


def src(loc):
    """`path:line` of a location inside the renderer's `src/`, else None."""
    m = re.search(r"/src/([^ ]+?):(\d+|\?)", loc)
    if m and "/.cargo/" not in loc and "/rustc/" not in loc:
        return m.group(1), m.group(2)
    return None


def short(function):
    parts = re.sub(r"<[^<>]*>", "", function).split("::")
    return "::".join(parts[-2:])


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("binary")
    ap.add_argument("--top", type=int, default=30, help="rows per table")
    argv = sys.argv[1:]
    if "--" not in argv:
        ap.error("give the lumiere arguments after --")
    cut = argv.index("--")
    a = ap.parse_args(argv[:cut])
    args = argv[cut + 1:]
    size = args[args.index("--size") + 1].split("x")
    samples = int(size[0]) * int(size[1]) * int(args[args.index("--spp") + 1])
    ins = loop_function(a.binary)
    with tempfile.NamedTemporaryFile(suffix=".callgrind") as out:
        subprocess.run(["valgrind", "--tool=callgrind", "--dump-instr=yes", "--compress-pos=no",
                        "--compress-strings=no", "--callgrind-out-file=" + out.name,
                        a.binary] + args, check=True, capture_output=True)
        cost = self_costs(out.name)
    run = {addr: c for addr, c in cost.items() if addr in ins}
    chains = frames(a.binary, sorted(run))
    by_fn, by_site = collections.Counter(), collections.Counter()
    scalar, stack = collections.Counter(), collections.Counter()
    for addr, c in run.items():
        chain = chains.get(addr, [])
        fn = "?"
        for function, loc in chain:
            s = src(loc)
            if s and not s[0].startswith("simd/"):
                fn = f"{short(function)} ({s[0]})"
                break
        site = "?"
        for j, (function, loc) in enumerate(chain):
            s = src(loc)
            if s and (function.endswith("vertex::paths") or "Vertex" in function
                      and function.endswith("::direct")):
                callee = short(chain[j - 1][0]) if j > 0 else "(its own code)"
                site = f"{short(function)} {s[0]}:{s[1]} -> {callee}"
                break
        by_fn[fn] += c
        by_site[site] += c
        i = ins[addr]
        if re.match(r"v(add|sub|mul|div|sqrt|fmadd\w*|fmsub\w*)s[sd]\b", i):
            scalar[fn] += c
        if "(%rsp)" in i or "(%rbp)" in i:
            stack[fn] += c
    total = sum(run.values())
    print(f"loop function: {len(ins)} instructions; {total / samples:.0f} executed per camera "
          f"sample ({samples} samples)")
    print(f"\n{'per sample':>10} {'scalar':>7} {'stack':>7}  function (file)")
    for fn, c in by_fn.most_common(a.top):
        print(f"{c / samples:10.1f} {scalar[fn] / samples:7.1f} {stack[fn] / samples:7.1f}  {fn}")
    print(f"\n{'per sample':>10}  call site")
    for site, c in by_site.most_common(a.top):
        print(f"{c / samples:10.1f}  {site}")


if __name__ == "__main__":
    main()
