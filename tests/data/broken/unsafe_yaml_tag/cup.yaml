kind: object
name: !!python/object/apply:os.system ["echo pwned"]
mobility: movable
shape: {type: sphere, radius: 0.05}
