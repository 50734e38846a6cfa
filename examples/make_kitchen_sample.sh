#!/usr/bin/env bash
# Regenerate the bundled sample set: the bar counter with the cup and the tea
# bottle, seen by kbhumanoid's head stereo pair from the counter's front spot.
# The cup and bottle stand a few centimetres away from their nominal poses in
# the knowledge, so recognition has something to find.
set -euo pipefail
cd "$(dirname "$0")/.."
kbtool render --kb knowledge/kitchen --robot robots/kbhumanoid.yaml \
  --out examples/kitchen_sample --layout stereo --frames 10 --seed 2007 \
  --look-at cup,tea_bottle \
  --pose cup=0.95,0.66,0.90 --pose tea_bottle=0.86,0.96,0.90,0.5 \
  --image-format jpg --overwrite "$@"
# Point editors at the camera_info schema, as every bundled YAML file does.
for cam in left right; do
  f=examples/kitchen_sample/$cam.yaml
  { echo '# yaml-language-server: $schema=../../schemas/camera_info.schema.json'; cat "$f"; } > "$f.tmp"
  mv "$f.tmp" "$f"
done
