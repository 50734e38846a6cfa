kind: objekt
name: cup
