kind: environment
name: kitchen
instances:
  - name: cup
    object: objects/mug.yaml
