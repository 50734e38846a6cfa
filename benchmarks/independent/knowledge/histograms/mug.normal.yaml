# Colour knowledge of 'mug' under 'normal' lighting, learned by
# kbtool learn-histogram. Bins: chromatic H-major, then S, then V; then white, black.
kind: histogram
object: mug
condition: normal
bins: {h: 16, s: 4, v: 1}
ranges:
  h: [0.0, 180.0]
  s: [0.0, 256.0]
  v: [0.0, 256.0]
achromatic: {enabled: true, s_min: 40, v_min: 20}
separability: 0.9203
provenance:
  tool: kbtool learn-histogram
  date: '2026-01-01T00:00:00Z'
  images: []
  region: mask (MuJoCo segmentation)
values: [0, 0.000034, 0.01335, 0.902246, 0, 0, 0.000576, 0.000068, 0, 0, 0.000068, 0, 0, 0, 0.000169, 0, 0, 0, 0.000102, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0.000068, 0.083319, 0, 0]
