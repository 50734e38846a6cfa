kind: environment
name: kitchen
instances:
  - name: a
    object: box.yaml
    parent: {instance: b}
  - name: b
    object: box.yaml
    parent: {instance: a}
