kind: object
name: lever
mobility: fixed
shape:
  type: urdf
  file: lever.urdf
  configuration: {lever_jiont: 0.3}
handles:
  - name: grip
    link: levr
