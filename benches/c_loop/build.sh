#!/bin/sh
# Builds the C limit line (loop.c) into a shared library outside the repository:
#   benches/c_loop/build.sh [OUT_DIR]   (default /tmp/bomac_c_loop)
# and writes gcc's vectorisation report (-fopt-info-vec) beside it.
# benches/c_limit.py runs this itself when loop.so is missing or older than loop.c.
set -eu
here=$(cd "$(dirname "$0")" && pwd)
out=${1:-/tmp/bomac_c_loop}
mkdir -p "$out"
rm -f "$out/vec.txt"  # gcc appends to its -fopt-info file
gcc -O3 -march=native -shared -fPIC -fopt-info-vec-optimized="$out/vec.txt" \
    -o "$out/loop.so" "$here/loop.c" -lm
echo "$out/loop.so"
