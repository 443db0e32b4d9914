#!/bin/bash
# Alternates the fluid-only and the full build of bench/fluid_only/fluid_step.cpp on the same
# dam break, ROUNDS times each (default 8), and prints each run's line, then the medians of
# the runs' medians per build. Usage: bench/fluid_only/interleave.sh [BUILD_DIR] [ROUNDS] [ARGS...]
# (ARGS go to both programs, e.g. --size 64k --threads 1). Run it on otherwise idle cores.
set -euo pipefail
build=${1:-build}
rounds=${2:-8}
shift $(( $# < 2 ? $# : 2 ))
export OMP_WAIT_POLICY=${OMP_WAIT_POLICY:-passive}
out=$(mktemp)
trap 'rm -f "$out"' EXIT
for ((r = 1; r <= rounds; ++r)); do
  for variant in fluids_only full; do
    "$build/bench/sph_fluid_step_$variant" "$@" | tee -a "$out"
  done
done
# The checksums must agree: the same scene, the same steps, the same bits.
if [ "$(grep -o 'checksum [0-9a-f]*' "$out" | sort -u | wc -l)" -ne 1 ]; then
  echo "the two builds disagree on the final state" >&2
  exit 1
fi
for variant in "fluids only" "full"; do
  grep "^$variant" "$out" | sed 's/.*median \([0-9.]*\) ms.*/\1/' | sort -g |
    awk -v v="$variant" '{a[NR] = $1} END {printf "%s: median of %d runs %.3f ms/step (runs %.3f to %.3f)\n", v, NR, (NR % 2 ? a[(NR + 1) / 2] : (a[NR / 2] + a[NR / 2 + 1]) / 2), a[1], a[NR]}'
done
