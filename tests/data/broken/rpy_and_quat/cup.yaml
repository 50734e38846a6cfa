kind: object
name: cup
mobility: movable
shape: {type: sphere, radius: 0.05}
handles:
  - name: body
    pose:
      xyz: [0.0, 0.0, 0.0]
      rpy: [0.0, 0.0, 1.0]
      quat: [0.0, 0.0, 0.0, 1.0]
