#!/usr/bin/env bash
# Tear style against rigidity gamma on the Figure 1 analogue (scenes/tearing/stylised_tear.json,
# 24,000 particles): runs it once per gamma, reads summary.json's crack_roughness (the RMS
# distance of the broken pairs between the two halves from their best-fit plane, in kernel
# supports h), and writes docs/images/roughness_vs_gamma.svg and a Markdown table on stdout.
#
#   scripts/roughness-vs-gamma.sh [PATH_TO_SPH]      (default: build/apps/sph)
#
# About 10 to 20 s per gamma on 2 cores.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
sph="${1:-$root/build/apps/sph}"
[[ -x "$sph" ]] || { echo "roughness-vs-gamma: no sph binary at $sph (build first)" >&2; exit 1; }
gammas=(0 0.1 0.3 0.5 0.7 0.85 1)
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

value() { sed -n "s/^ *\"$1\": *\\([-0-9.e+]*\\).*/\\1/p" "$2"; }
echo "| gamma | crack roughness (h) | pairs between the halves | pieces | broken pairs | disks |"
echo "|---|---|---|---|---|---|"
: > "$work/points"
for g in "${gammas[@]}"; do
  "$sph" run "$root/scenes/tearing/stylised_tear.json" --out "$work/g$g" --every 500 --quiet \
    --set "materials.jelly.tearing.rigidity=$g" > /dev/null
  s="$work/g$g/summary.json"
  r="$(value crack_roughness "$s")"
  echo "| $g | $(printf '%.3f' "$r") | $(value crack_pairs "$s") | $(value pieces "$s") | $(value broken_pairs "$s") | $(value disks "$s") |"
  echo "$g $r" >> "$work/points"
done

# The plot: roughness against gamma, axes from 0 to 1 and from 0 to the largest value.
awk -v out="$root/docs/images/roughness_vs_gamma.svg" '
  { g[NR] = $1; r[NR] = $2; if ($2 > top) top = $2 }
  END {
    top = int(top * 10 + 1.999) / 10
    W = 480; H = 320; L = 60; R = 20; T = 20; B = 50
    printf "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%d\" height=\"%d\" font-family=\"sans-serif\" font-size=\"12\">\n", W, H > out
    printf "<rect width=\"100%%\" height=\"100%%\" fill=\"white\"/>\n" > out
    printf "<line x1=\"%d\" y1=\"%d\" x2=\"%d\" y2=\"%d\" stroke=\"black\"/>\n", L, H - B, W - R, H - B > out
    printf "<line x1=\"%d\" y1=\"%d\" x2=\"%d\" y2=\"%d\" stroke=\"black\"/>\n", L, T, L, H - B > out
    for (k = 0; k <= 5; ++k) {
      x = L + k / 5 * (W - L - R); y = H - B - k / 5 * (H - T - B)
      printf "<text x=\"%.1f\" y=\"%d\" text-anchor=\"middle\">%.1f</text>\n", x, H - B + 16, k / 5 > out
      printf "<text x=\"%d\" y=\"%.1f\" text-anchor=\"end\">%.2f</text>\n", L - 6, y + 4, k / 5 * top > out
      printf "<line x1=\"%d\" y1=\"%.1f\" x2=\"%d\" y2=\"%.1f\" stroke=\"#ddd\"/>\n", L, y, W - R, y > out
    }
    printf "<text x=\"%d\" y=\"%d\" text-anchor=\"middle\">rigidity gamma</text>\n", (L + W - R) / 2, H - 12 > out
    printf "<text x=\"16\" y=\"%d\" text-anchor=\"middle\" transform=\"rotate(-90 16 %d)\">crack roughness (h)</text>\n", (T + H - B) / 2, (T + H - B) / 2 > out
    path = ""
    for (k = 1; k <= NR; ++k) {
      x = L + g[k] * (W - L - R); y = H - B - r[k] / top * (H - T - B)
      path = path (k == 1 ? "M" : " L") sprintf("%.1f %.1f", x, y)
      printf "<circle cx=\"%.1f\" cy=\"%.1f\" r=\"4\" fill=\"#c33\"/>\n", x, y > out
    }
    printf "<path d=\"%s\" fill=\"none\" stroke=\"#c33\" stroke-width=\"2\"/>\n", path > out
    printf "<text x=\"%d\" y=\"%d\">stylised_tear.json, 24,000 particles</text>\n", L + 10, T + 14 > out
    printf "</svg>\n" > out
  }' "$work/points"
echo
echo "wrote docs/images/roughness_vs_gamma.svg"
