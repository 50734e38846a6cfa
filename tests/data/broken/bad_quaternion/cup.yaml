kind: object
name: cup
mobility: movable
shape:
  type: cylinder
  radius: 0.04
  length: 0.1
  origin: {xyz: [0, 0, 0.05], quat: [0, 0, 0.5, 0.5]}
