#!/usr/bin/env bash
# Builds the libFuzzer targets (tests/fuzz/, clang with AddressSanitizer and
# UndefinedBehaviorSanitizer) in build-fuzz/ and runs each for SECONDS (default 60):
#   fuzz_scene          scene text -> JSON parser, scene validation, build_system
#   fuzz_particle_file  CSV and PLY particle files
#   fuzz_mesh_file      OBJ meshes, VTP and PLY frames
# Each first replays tests/fuzz/regressions/<target>/ (inputs that once crashed), then fuzzes
# from tests/fuzz/corpus/<target>/ (and scenes/ for the scene target) in a scratch copy.
# A crash leaves its input in build-fuzz/artifacts/<target>/ and fails the script: copy it
# into tests/fuzz/regressions/<target>/ once fixed.
#
#   scripts/fuzz.sh [SECONDS]
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
seconds="${1:-60}"
build="$root/build-fuzz"
cmake -S "$root" -B "$build" -DCMAKE_CXX_COMPILER=clang++ -DSPH_FUZZ=ON -DCMAKE_BUILD_TYPE=Release > /dev/null
cmake --build "$build" -j"$(nproc 2>/dev/null || echo 2)" 2>&1 | grep -E "error|warning: " || true

work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
status=0
for target in fuzz_scene fuzz_particle_file fuzz_mesh_file; do
  binary="$build/tests/fuzz/$target"
  [[ -x "$binary" ]] || { echo "fuzz: $binary was not built" >&2; exit 1; }
  regressions="$root/tests/fuzz/regressions/$target"
  if compgen -G "$regressions/*" > /dev/null; then
    echo "fuzz: $target: replaying $(ls "$regressions" | wc -l) regression inputs"
    "$binary" -runs=0 "$regressions"/* > "$work/$target.replay.log" 2>&1 || {
      tail -40 "$work/$target.replay.log"; echo "fuzz: $target: a regression input fails again" >&2; status=1; continue; }
  fi
  corpus="$work/$target"
  mkdir -p "$corpus" "$build/artifacts/$target"
  cp "$root/tests/fuzz/corpus/$target"/* "$corpus"/ 2>/dev/null || true
  [[ "$target" == fuzz_scene ]] && find "$root/scenes" "$root/tests/scenes" -name '*.json' -exec cp {} "$corpus"/ \;
  echo "fuzz: $target: $seconds s from $(ls "$corpus" | wc -l) seeds"
  if ! "$binary" -max_total_time="$seconds" -timeout=20 -rss_limit_mb=4096 -print_final_stats=1 \
       -artifact_prefix="$build/artifacts/$target/" "$corpus" > "$work/$target.log" 2>&1; then
    tail -60 "$work/$target.log"
    echo "fuzz: $target: found a failing input in $build/artifacts/$target/" >&2
    status=1
  else
    grep -E "stat::number_of_executed_units|cov:" "$work/$target.log" | tail -2 | sed "s/^/fuzz: $target: /"
  fi
done
exit $status
