kind: object
name: lever
mobility: fixed
shape: {type: urdf, file: lever.urdf}
