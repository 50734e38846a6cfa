kind: object
name: cup
mobility: movable
shape: {type: sphere, radius: 0.05}
visual:
  color:
    enabled: true
    bins: {h: 2, s: 1, v: 1}
    achromatic: {enabled: true}
    conditions:
      - name: normal
        values: [0.5, 0.5]
