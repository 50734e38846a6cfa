kind: object
name: cup
mobility: movable
shape: {type: sphere, radius: 0.05}
mobility: fixed
