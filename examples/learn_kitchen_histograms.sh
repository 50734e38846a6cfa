#!/usr/bin/env bash
# Learn the bundled colour knowledge of the cup and the tea bottle from a
# rendered training set (not the sample set, which is kept for testing):
# normal light, and a dim warm light (a low-wattage bulb in the evening).
set -euo pipefail
cd "$(dirname "$0")/.."
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
kbtool render --kb knowledge/kitchen --out "$tmp/normal" --layout mono --frames 8 --seed 99 \
  --randomize --distractors 2
kbtool render --kb knowledge/kitchen --out "$tmp/dim" --layout mono --frames 8 --seed 98 \
  --randomize --distractors 2 --light-intensity 0.4 --ambient 0.18 --light-color 1.0,0.78,0.5
for obj in cup tea_bottle; do
  kbtool learn-histogram "$obj" --kb knowledge/kitchen --pose-from "$tmp/normal" --condition normal
  kbtool learn-histogram "$obj" --kb knowledge/kitchen --pose-from "$tmp/dim" --condition dim_warm
done
