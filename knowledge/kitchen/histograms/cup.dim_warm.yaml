# yaml-language-server: $schema=../../../schemas/histogram.schema.json
# Colour knowledge of 'cup' under 'dim_warm' lighting, learned by
# kbtool learn-histogram. Bins: chromatic H-major, then S, then V; then white, black.
kind: histogram
object: cup
condition: dim_warm
bins: {h: 16, s: 4, v: 1}
ranges:
  h: [0.0, 180.0]
  s: [0.0, 256.0]
  v: [0.0, 256.0]
achromatic: {enabled: true, s_min: 40, v_min: 20}
separability: 0.969
provenance:
  tool: kbtool learn-histogram
  date: '2026-12-13T05:19:38Z'
  images:
  - {path: /tmp/tmp.POxV3ijmjK/dim/images/000000.png, sha256: 4560b0170addbfdc3faec1278437c0d1c6338c3872209bd02d398e84b02f3ddf,
    pixels: 5784}
  - {path: /tmp/tmp.POxV3ijmjK/dim/images/000001.png, sha256: faadb017d8bf9a3e75389d1f683d391d7bea3bfaa430a0f98e7b86c995801155,
    pixels: 4514}
  - {path: /tmp/tmp.POxV3ijmjK/dim/images/000002.png, sha256: 4fe507eccc75e6f187a0868ce5af98edc9ad0718635fc4addff5e0ba59a3f0b5,
    pixels: 10017}
  - {path: /tmp/tmp.POxV3ijmjK/dim/images/000003.png, sha256: 5107e2cd468e5169ec41132284e89afd2162cdf33f76e54479e4811106c358f3,
    pixels: 4322}
  - {path: /tmp/tmp.POxV3ijmjK/dim/images/000004.png, sha256: 1758016b5f98db226661d00058a25b1881c5d5cd83ddb1beebf7eef02141a80f,
    pixels: 4394}
  - {path: /tmp/tmp.POxV3ijmjK/dim/images/000005.png, sha256: 9ca323e0b6e728d824d4f7260d4ddaa3b0dac0010c85c3d45518bafa07e41e47,
    pixels: 5632}
  - {path: /tmp/tmp.POxV3ijmjK/dim/images/000006.png, sha256: f5add4132c5f48840ce409f2e59fa37e360cd5c3c3c989add7daca5cf707cdf7,
    pixels: 5274}
  - {path: /tmp/tmp.POxV3ijmjK/dim/images/000007.png, sha256: 68e0bc65c3ea4864fc774a02e14cf9293ced40ed14fd265870cb60dbc7746ce9,
    pixels: 8721}
  region: pose-from /tmp/tmp.POxV3ijmjK/dim
values: [0, 0, 0.996198, 0.003761, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0.000041, 0, 0, 0]
