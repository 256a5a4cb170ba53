#!/usr/bin/env bash
# Installs the peers lumiere is timed against (nothing here is committed but this script):
# Embree's tutorials (Debian embree-tools: `pathtracer`, with /usr/share/doc/embree3/models),
# Mitsuba 3.9.1 and numpy (for equal_error.py) from PyPI, and LLVM 19 for Mitsuba's llvm_ad_rgb
# variant (LLVM 14/15 abort).
set -euo pipefail
command -v pathtracer >/dev/null || apt-get install -y embree-tools
test -e /usr/lib/x86_64-linux-gnu/libLLVM.so.19.1 || apt-get install -y libllvm19
python3 -c 'import mitsuba' 2>/dev/null || pip install mitsuba==3.9.1
python3 -c 'import numpy' 2>/dev/null || pip install numpy
echo "export DRJIT_LIBLLVM_PATH=/usr/lib/x86_64-linux-gnu/libLLVM.so.19.1"
