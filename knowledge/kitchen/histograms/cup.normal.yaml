# yaml-language-server: $schema=../../../schemas/histogram.schema.json
# Colour knowledge of 'cup' under 'normal' lighting, learned by
# kbtool learn-histogram. Bins: chromatic H-major, then S, then V; then white, black.
kind: histogram
object: cup
condition: normal
bins: {h: 16, s: 4, v: 4}
ranges:
  h: [0.0, 180.0]
  s: [0.0, 256.0]
  v: [0.0, 256.0]
achromatic: {enabled: true, s_min: 40, v_min: 40}
separability: 0.9655
provenance:
  tool: kbtool learn-histogram
  date: '2026-12-13T04:04:31Z'
  images:
  - {path: /tmp/tmp.JBmZiBTLex/normal/images/000000.png, sha256: c1d5a9aab6273912726994bd9301de5113c0e0a21872b2332bbeb146b96eee8f,
    pixels: 2379}
  - {path: /tmp/tmp.JBmZiBTLex/normal/images/000001.png, sha256: de5cb4435123b7b84445c44b5dbaba81619433161746c5cc38ab28e935c069f8,
    pixels: 10813}
  - {path: /tmp/tmp.JBmZiBTLex/normal/images/000003.png, sha256: 6f50af572b25c8b6c97945211d1e6664b198b12770188edd0580396dbda209fb,
    pixels: 8893}
  - {path: /tmp/tmp.JBmZiBTLex/normal/images/000004.png, sha256: 970f6f18abee47799f31eeecb450315b1f05ffee5178982de67488abc5a83550,
    pixels: 1976}
  - {path: /tmp/tmp.JBmZiBTLex/normal/images/000005.png, sha256: 60d6c2b3f7efd789875df52b0e4b127cd013f4065d0221e45134111b0664fb11,
    pixels: 5247}
  - {path: /tmp/tmp.JBmZiBTLex/normal/images/000006.png, sha256: d2de040f4657841076dc8274d3d13daad60e947a8ae3af1805a147e8079865b0,
    pixels: 8666}
  - {path: /tmp/tmp.JBmZiBTLex/normal/images/000007.png, sha256: ce81ebac28d82958c7116073d8ba274fb8e99dd9f1ff994817cd2744acbdd8e1,
    pixels: 5339}
  region: pose-from /tmp/tmp.JBmZiBTLex/normal
values: [0, 0, 0, 0, 0, 0, 0.002009, 0.001385, 0, 0.003809, 0.515388, 0.473692, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0.000023, 0, 0, 0.000046, 0.003417, 0.000231, 0, 0, 0, 0, 0, 0]
