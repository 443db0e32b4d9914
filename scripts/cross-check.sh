#!/usr/bin/env bash
# Compiles (syntax and types only, -fsyntax-only) every source file of the solver's libraries,
# common/ fluids/ elastic/ fracture/, with Debian's cross compiler for 64-bit ARM, so that no
# x86-only header or intrinsic slips outside its `#if defined(__AVX2__)`. Nothing is linked
# or run: the check is that another processor family's build gets past the compiler (the
# README, "Building"). Usage: scripts/cross-check.sh [COMPILER]; the default is
# aarch64-linux-gnu-g++ (package g++-aarch64-linux-gnu, in scripts/debian-packages.txt).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
compiler="${1:-aarch64-linux-gnu-g++}"
if [[ $# -eq 0 && "$(dpkg --print-architecture)" != amd64 ]]; then
  echo "cross-check: the host is $(dpkg --print-architecture), not amd64: its own build is the check"
  exit 0
fi
command -v "$compiler" >/dev/null || { echo "cross-check: $compiler not found (run scripts/install-deps.sh)" >&2; exit 1; }
jobs="$(nproc)"
logs="$(mktemp -d)"
trap 'rm -rf "$logs"' EXIT
# A cross compiler searches its own sysroot only; the header-only libraries (Eigen, and any
# other in /usr/include) are the same for every architecture, so /usr/include comes last.
flags=(-fsyntax-only -std=c++20 -fopenmp -ffp-contract=off -Wall -Wextra -Wno-missing-field-initializers -Werror
       -I. -isystem /usr/include/eigen3 -idirafter /usr/include)
mapfile -t files < <(ls common/*.cpp fluids/*.cpp elastic/*.cpp fracture/*.cpp)
# Each file compiled with its log in $logs (named after its path); the failures' paths listed.
export logs
printf '%s\n' "${files[@]}" |
  xargs -P "$jobs" -I{} bash -c 'f="$1"; shift; "$@" "$f" > "$logs/${f//\//_}.log" 2>&1 || echo "$f"' _ {} \
    "$compiler" "${flags[@]}" > "$logs/failed"
if [[ -s "$logs/failed" ]]; then
  while read -r f; do
    echo "cross-check: $f does not compile with $compiler:" >&2
    head -20 "$logs/${f//\//_}.log" >&2
  done < "$logs/failed"
  exit 1
fi
echo "cross-check: ${#files[@]} files of common/ fluids/ elastic/ fracture/ compile with $compiler"
