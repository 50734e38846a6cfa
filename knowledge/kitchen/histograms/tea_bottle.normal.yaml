# yaml-language-server: $schema=../../../schemas/histogram.schema.json
# Colour knowledge of 'tea_bottle' under 'normal' lighting, learned by
# kbtool learn-histogram. Bins: chromatic H-major, then S, then V; then white, black.
kind: histogram
object: tea_bottle
condition: normal
bins: {h: 16, s: 4, v: 4}
ranges:
  h: [0.0, 180.0]
  s: [0.0, 256.0]
  v: [0.0, 256.0]
achromatic: {enabled: true, s_min: 40, v_min: 40}
separability: 0.7976
provenance:
  tool: kbtool learn-histogram
  date: '2026-12-13T04:04:36Z'
  images:
  - {path: /tmp/tmp.JBmZiBTLex/normal/images/000000.png, sha256: c1d5a9aab6273912726994bd9301de5113c0e0a21872b2332bbeb146b96eee8f,
    pixels: 13197}
  - {path: /tmp/tmp.JBmZiBTLex/normal/images/000001.png, sha256: de5cb4435123b7b84445c44b5dbaba81619433161746c5cc38ab28e935c069f8,
    pixels: 9884}
  - {path: /tmp/tmp.JBmZiBTLex/normal/images/000002.png, sha256: 2afc3db96768fd1b371645783479f7b3305b92bd2353abc5f3e8d3c08e5c76d3,
    pixels: 12016}
  - {path: /tmp/tmp.JBmZiBTLex/normal/images/000003.png, sha256: 6f50af572b25c8b6c97945211d1e6664b198b12770188edd0580396dbda209fb,
    pixels: 10645}
  - {path: /tmp/tmp.JBmZiBTLex/normal/images/000004.png, sha256: 970f6f18abee47799f31eeecb450315b1f05ffee5178982de67488abc5a83550,
    pixels: 13621}
  - {path: /tmp/tmp.JBmZiBTLex/normal/images/000005.png, sha256: 60d6c2b3f7efd789875df52b0e4b127cd013f4065d0221e45134111b0664fb11,
    pixels: 10212}
  - {path: /tmp/tmp.JBmZiBTLex/normal/images/000006.png, sha256: d2de040f4657841076dc8274d3d13daad60e947a8ae3af1805a147e8079865b0,
    pixels: 6992}
  - {path: /tmp/tmp.JBmZiBTLex/normal/images/000007.png, sha256: ce81ebac28d82958c7116073d8ba274fb8e99dd9f1ff994817cd2744acbdd8e1,
    pixels: 8609}
  region: pose-from /tmp/tmp.JBmZiBTLex/normal
values: [0, 0, 0, 0.000035, 0, 0.000035, 0.000059, 0.000294, 0, 0.000282, 0.025935, 0.012715, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0.016648, 0.103726, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0.001104, 0.005964, 0.000059, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0.00007, 0, 0, 0.105018, 0.631527, 0.078308, 0, 0.000059, 0.000094, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0.005718, 0.011682, 0.00034, 0, 0.000117, 0.000023, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0.000176, 0, 0, 0, 0, 0, 0.000012, 0]
