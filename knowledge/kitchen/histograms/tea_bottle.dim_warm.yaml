# yaml-language-server: $schema=../../../schemas/histogram.schema.json
# Colour knowledge of 'tea_bottle' under 'dim_warm' lighting, learned by
# kbtool learn-histogram. Bins: chromatic H-major, then S, then V; then white, black.
kind: histogram
object: tea_bottle
condition: dim_warm
bins: {h: 16, s: 4, v: 1}
ranges:
  h: [0.0, 180.0]
  s: [0.0, 256.0]
  v: [0.0, 256.0]
achromatic: {enabled: true, s_min: 40, v_min: 20}
separability: 0.9856
provenance:
  tool: kbtool learn-histogram
  date: '2026-12-13T05:19:44Z'
  images:
  - {path: /tmp/tmp.POxV3ijmjK/dim/images/000000.png, sha256: 4560b0170addbfdc3faec1278437c0d1c6338c3872209bd02d398e84b02f3ddf,
    pixels: 8775}
  - {path: /tmp/tmp.POxV3ijmjK/dim/images/000001.png, sha256: faadb017d8bf9a3e75389d1f683d391d7bea3bfaa430a0f98e7b86c995801155,
    pixels: 5574}
  - {path: /tmp/tmp.POxV3ijmjK/dim/images/000002.png, sha256: 4fe507eccc75e6f187a0868ce5af98edc9ad0718635fc4addff5e0ba59a3f0b5,
    pixels: 6346}
  - {path: /tmp/tmp.POxV3ijmjK/dim/images/000003.png, sha256: 5107e2cd468e5169ec41132284e89afd2162cdf33f76e54479e4811106c358f3,
    pixels: 8372}
  - {path: /tmp/tmp.POxV3ijmjK/dim/images/000004.png, sha256: 1758016b5f98db226661d00058a25b1881c5d5cd83ddb1beebf7eef02141a80f,
    pixels: 14418}
  - {path: /tmp/tmp.POxV3ijmjK/dim/images/000005.png, sha256: 9ca323e0b6e728d824d4f7260d4ddaa3b0dac0010c85c3d45518bafa07e41e47,
    pixels: 5303}
  - {path: /tmp/tmp.POxV3ijmjK/dim/images/000006.png, sha256: f5add4132c5f48840ce409f2e59fa37e360cd5c3c3c989add7daca5cf707cdf7,
    pixels: 7147}
  - {path: /tmp/tmp.POxV3ijmjK/dim/images/000007.png, sha256: 68e0bc65c3ea4864fc774a02e14cf9293ced40ed14fd265870cb60dbc7746ce9,
    pixels: 6466}
  region: pose-from /tmp/tmp.POxV3ijmjK/dim
values: [0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0.009247, 0.000481, 0, 0, 0.746926, 0.213522, 0, 0, 0.028157, 0.001667, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0]
