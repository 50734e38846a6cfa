kind: object
name: box
mobility: fixed
shape: {type: box, size: [0.1, 0.1, 0.1]}
