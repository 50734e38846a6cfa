kind: object
name: cup
mobility: movable
handles:
  - name: body
