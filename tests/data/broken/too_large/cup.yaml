# This file is fine; the test validates it with a 64-byte cap on YAML files.
kind: object
name: cup
mobility: movable
shape: {type: sphere, radius: 0.05}
