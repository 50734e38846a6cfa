# yaml-language-server: $schema=../../../schemas/histogram.schema.json
# Colour knowledge of 'tea_bottle' under 'normal' lighting, learned by
# kbtool learn-histogram. Bins: chromatic H-major, then S, then V; then white, black.
kind: histogram
object: tea_bottle
condition: normal
bins: {h: 16, s: 4, v: 1}
ranges:
  h: [0.0, 180.0]
  s: [0.0, 256.0]
  v: [0.0, 256.0]
achromatic: {enabled: true, s_min: 40, v_min: 20}
separability: 0.9745
provenance:
  tool: kbtool learn-histogram
  date: '2026-12-13T05:19:41Z'
  images:
  - {path: /tmp/tmp.POxV3ijmjK/normal/images/000000.png, sha256: 9173eaa3688763b88ee4eed847c12afe30f0d2ba3afc20a5bf136e7197371c34,
    pixels: 14111}
  - {path: /tmp/tmp.POxV3ijmjK/normal/images/000001.png, sha256: e43c522845e0b74eba7620cac903d2b5a759b60840a6d97ea248da6e9bfd2f64,
    pixels: 11525}
  - {path: /tmp/tmp.POxV3ijmjK/normal/images/000002.png, sha256: c56b167f3394ec773567b99e1e125e545de603fe4cd794f1845781e6ab65e7ff,
    pixels: 9193}
  - {path: /tmp/tmp.POxV3ijmjK/normal/images/000003.png, sha256: e8de0a1438667e019be7b65646c63bd2c4a78c62062e0dfc4c8d845148ca8b55,
    pixels: 8529}
  - {path: /tmp/tmp.POxV3ijmjK/normal/images/000004.png, sha256: 286ae897bd82d1d7fd33ed800557ab618d0bff18373269c33d1adf959a39143a,
    pixels: 7358}
  - {path: /tmp/tmp.POxV3ijmjK/normal/images/000005.png, sha256: 859c4d46d451e270c3f467d0cfd7dd2c47aff14638129985cb1aeb0765f3d177,
    pixels: 8164}
  - {path: /tmp/tmp.POxV3ijmjK/normal/images/000006.png, sha256: fd351cf65a1ccbc09abfd041463a5cd7c42dabd351844644a90b4209d8d53002,
    pixels: 8300}
  - {path: /tmp/tmp.POxV3ijmjK/normal/images/000007.png, sha256: 3ca25b09f992047fd6c253b8bbdaba97ded31c3b9e58586ff2ab07dcc273e3ff,
    pixels: 7337}
  region: pose-from /tmp/tmp.POxV3ijmjK/normal
values: [0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0.008441, 0, 0, 0.000107, 0.970048, 0.000174, 0, 0, 0.021029, 0.000201, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0]
