# Colour knowledge of 'bottle' under 'dim' lighting, learned by
# kbtool learn-histogram. Bins: chromatic H-major, then S, then V; then white, black.
kind: histogram
object: bottle
condition: dim
bins: {h: 16, s: 4, v: 1}
ranges:
  h: [0.0, 180.0]
  s: [0.0, 256.0]
  v: [0.0, 256.0]
achromatic: {enabled: true, s_min: 40, v_min: 20}
separability: 0.6765
provenance:
  tool: kbtool learn-histogram
  date: '2026-01-01T00:00:00Z'
  images: []
  region: mask (MuJoCo segmentation)
values: [0, 0, 0.000046, 0.000296, 0, 0, 0.001687, 0.001231, 0, 0.000046, 0.002577, 0.001049, 0, 0.000023, 0.002827, 0.001505, 0, 0, 0.039242, 0.169692, 0, 0.000023, 0.042092, 0.033063, 0, 0, 0.000091, 0.000182, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0.704328]
