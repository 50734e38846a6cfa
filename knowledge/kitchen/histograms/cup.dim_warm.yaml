# yaml-language-server: $schema=../../../schemas/histogram.schema.json
# Colour knowledge of 'cup' under 'dim_warm' lighting, learned by
# kbtool learn-histogram. Bins: chromatic H-major, then S, then V; then white, black.
kind: histogram
object: cup
condition: dim_warm
bins: {h: 16, s: 4, v: 4}
ranges:
  h: [0.0, 180.0]
  s: [0.0, 256.0]
  v: [0.0, 256.0]
achromatic: {enabled: true, s_min: 40, v_min: 40}
separability: 0.9683
provenance:
  tool: kbtool learn-histogram
  date: '2026-12-13T04:04:34Z'
  images:
  - {path: /tmp/tmp.JBmZiBTLex/dim/images/000000.png, sha256: 829aefede75735f16814a976eacb74d6787a09a602a8babd7943721f5b09a76e,
    pixels: 6914}
  - {path: /tmp/tmp.JBmZiBTLex/dim/images/000001.png, sha256: 53ae83b7bd1a9ca41fe5505d7ae8d768332b0ac40f2e9ce8724ad6427f8a945a,
    pixels: 6016}
  - {path: /tmp/tmp.JBmZiBTLex/dim/images/000002.png, sha256: 988811e19eb5074a505b86b2319f3cc6cdf307583e78df086ef4f7374ac84ede,
    pixels: 11497}
  - {path: /tmp/tmp.JBmZiBTLex/dim/images/000003.png, sha256: cb7087cd17b943f8aa02392c81b20bc035458d8248a441e1790433db36f427e5,
    pixels: 4131}
  - {path: /tmp/tmp.JBmZiBTLex/dim/images/000004.png, sha256: 9aa3ab985376c7f34e73c45c246320b74923668548ae0bbbb43b1f317c857715,
    pixels: 4889}
  - {path: /tmp/tmp.JBmZiBTLex/dim/images/000005.png, sha256: 26f886cc25911b4c94e3f5fb8bf3ec866f98d95644626b61c89742395b32ed08,
    pixels: 6006}
  - {path: /tmp/tmp.JBmZiBTLex/dim/images/000006.png, sha256: 3b5bf1362b4b49dd44fb6afcf526079a1bb180ef238ab67f9da3cde2cb968023,
    pixels: 3374}
  - {path: /tmp/tmp.JBmZiBTLex/dim/images/000007.png, sha256: 0a369dc4d5db788a3f24f92f62476b6a8ba231aad85c6ff6739c4eabb5d6cf71,
    pixels: 8249}
  region: pose-from /tmp/tmp.JBmZiBTLex/dim
values: [0, 0, 0, 0, 0, 0, 0, 0, 0, 0.27136, 0.725096, 0.000059, 0, 0.002584, 0.000861, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0.00002, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0.00002, 0, 0, 0, 0, 0, 0, 0, 0]
