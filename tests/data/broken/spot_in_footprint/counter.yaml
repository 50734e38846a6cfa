kind: object
name: counter
mobility: fixed
shape: {type: box, size: [0.5, 1.0, 0.9], origin: {xyz: [0, 0, 0.45]}}
