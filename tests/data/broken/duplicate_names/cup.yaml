kind: object
name: cup
mobility: movable
shape: {type: cylinder, radius: 0.04, length: 0.1}
handles:
  - name: body
  - name: body
