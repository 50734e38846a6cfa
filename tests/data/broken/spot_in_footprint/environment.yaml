kind: environment
name: kitchen
spots:
  - {name: front, xy: [1.0, 0.1], yaw: 0.0}
instances:
  - name: counter
    object: counter.yaml
    pose: {xyz: [1.0, 0.0, 0.0]}
