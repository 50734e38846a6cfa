kind: object
name: bottle
mobility: movable
shape:
  type: mesh
  file: bottle.ply
