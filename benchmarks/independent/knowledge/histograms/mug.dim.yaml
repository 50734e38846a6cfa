# Colour knowledge of 'mug' under 'dim' lighting, learned by
# kbtool learn-histogram. Bins: chromatic H-major, then S, then V; then white, black.
kind: histogram
object: mug
condition: dim
bins: {h: 16, s: 4, v: 1}
ranges:
  h: [0.0, 180.0]
  s: [0.0, 256.0]
  v: [0.0, 256.0]
achromatic: {enabled: true, s_min: 40, v_min: 20}
separability: 0.8495
provenance:
  tool: kbtool learn-histogram
  date: '2026-01-01T00:00:00Z'
  images: []
  region: mask (MuJoCo segmentation)
values: [0, 0, 0.000616, 0.80132, 0, 0, 0.000145, 0.000762, 0, 0, 0, 0, 0, 0, 0, 0.000109, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0.000145, 0.18432, 0, 0.012583]
