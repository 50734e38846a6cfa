kind: histogram
object: cup
condition: normal
bins: {h: 2, s: 1, v: 1}
achromatic: {enabled: false}
values: [0.7, 0.7]
