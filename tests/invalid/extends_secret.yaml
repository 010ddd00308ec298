extends: [/etc/shadow, data/binary.yaml, data/passwd.yaml]
name: secret
duration: 5
path: {type: line}
