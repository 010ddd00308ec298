extends: [bases/syntax.yaml, bases/dupes.yaml, "a\0b.yaml"]
name: broken
name: again
