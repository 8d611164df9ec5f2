"""The sweep engine's tasks: one module per (plant, task), each defining one ``Task`` object.

``base`` holds the Task interface and the per-chunk Context; ``wheelie`` and ``balance`` the two
plants' shared behaviour (parameters, controllers, operating modes); the other modules one task each.
``wheeliekit.sweeps.registry`` lists them. This package module imports nothing, so a task module's
imports never run another task's.
"""
