name: tag
duration: 5
path: !!python/object/apply:os.system {args: [ls]}
robot: !!python/tuple [1]
