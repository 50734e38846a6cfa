kind: object
name: bottle
mobility: movable
shape:
  type: mesh
  file: bottle.obj
visual:
  shape: {enabled: true, sigma: 0.01}
