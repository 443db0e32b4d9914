#!/usr/bin/env bash
# The pictures in the README and docs/tearing.md, made from runs with `sph run --render`:
#   docs/images/default_scene.png      the default scene (make run) at 1 s
#   docs/images/tear_gamma_0.85.png    the Figure 1 analogue at gamma 0.85 ...
#   docs/images/tear_gamma_0.3.png     ... and at 0.3, coloured by piece, after the tear
#   docs/images/tear_gamma_0.3_surface.png  the same frame drawn as its surfaces (sph render --surface)
#   docs/images/peel_slow.png          the Figure 5 peel, slow ...
#   docs/images/peel_fast.png          ... and fast, coloured by damage
#
#   scripts/render-docs-images.sh [PATH_TO_SPH]      (default: build/apps/sph)
#
# About two minutes on 2 cores (the two 24,000-particle runs take most of it).
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
sph="${1:-$root/build/apps/sph}"
[[ -x "$sph" ]] || { echo "render-docs-images: no sph binary at $sph (build first)" >&2; exit 1; }
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
images="$root/docs/images"
mkdir -p "$images"

# run NAME SCENE FRAME_STEP OUT_PNG [sph run options...]: runs to FRAME_STEP, keeps its last frame.
run() {
  local name="$1" scene="$2" step="$3" png="$4"
  shift 4
  "$sph" run "$scene" --out "$work/$name" --steps "$step" --every "$step" --quiet --render --no-video "$@" > /dev/null
  cp "$work/$name/frames/$(printf 'frame_%06d.png' 1)" "$images/$png"
  echo "wrote docs/images/$png"
}

# At 1 s the two halves float apart on the pool.
run default "$root/scenes/default.json" 5000 default_scene.png --width 800 --height 450
# The tear has run its course by step 400 (2 s) at both gammas.
run rigid "$root/scenes/tearing/stylised_tear.json" 400 tear_gamma_0.85.png --colour piece --width 640 --height 400
run soft "$root/scenes/tearing/stylised_tear_soft.json" 400 tear_gamma_0.3.png --colour piece --width 640 --height 400
"$sph" render "$work/soft" --surface --colour piece --width 640 --height 400 --no-video --quiet > /dev/null
cp "$work/soft/frames/$(printf 'frame_%06d.png' 1)" "$images/tear_gamma_0.3_surface.png"
echo "wrote docs/images/tear_gamma_0.3_surface.png"
run slow "$root/scenes/tearing/fibre_peel_slow.json" 600 peel_slow.png --colour damage --width 640 --height 400 --no-box
run fast "$root/scenes/tearing/fibre_peel_fast.json" 240 peel_fast.png --colour damage --width 640 --height 400 --no-box
