kind: object
name: box
mobility: fixed
shape:
  type: box
  size: [0.5, 0.0, 0.9]
