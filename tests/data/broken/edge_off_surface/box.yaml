kind: object
name: box
mobility: fixed
shape: {type: box, size: [1.0, 1.0, 1.0], origin: {xyz: [0, 0, 0.5]}}
visual:
  edges:
    enabled: true
    segments:
      - [-0.5, -0.5, 1.0, 0.5, -0.5, 1.0]
      - [-0.5, -0.5, 1.2, 0.5, -0.5, 1.2]
