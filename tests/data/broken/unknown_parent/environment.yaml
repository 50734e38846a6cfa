kind: environment
name: kitchen
instances:
  - name: counter
    object: box.yaml
  - name: cup
    object: box.yaml
    parent: {instance: countr}
