# Colour knowledge of 'bottle' under 'normal' lighting, learned by
# kbtool learn-histogram. Bins: chromatic H-major, then S, then V; then white, black.
kind: histogram
object: bottle
condition: normal
bins: {h: 16, s: 4, v: 1}
ranges:
  h: [0.0, 180.0]
  s: [0.0, 256.0]
  v: [0.0, 256.0]
achromatic: {enabled: true, s_min: 40, v_min: 20}
separability: 0.9938
provenance:
  tool: kbtool learn-histogram
  date: '2026-01-01T00:00:00Z'
  images: []
  region: mask (MuJoCo segmentation)
values: [0, 0, 0, 0, 0, 0.000113, 0, 0, 0, 0.00132, 0.000038, 0, 0, 0.003678, 0.000547, 0, 0, 0.001868, 0.005376, 0.000094, 0.000038, 0.002547, 0.792949, 0.17519, 0.000019, 0.000113, 0.002962, 0.013148, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0]
