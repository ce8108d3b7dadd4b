"""The simulation: what happens in the push world, independent of any task or observation.

``physics`` (:class:`PushWorld`, the only pymunk user), ``floor`` and ``friction`` (the
limit-surface floor model), ``push_mechanics`` (quasi-static push bounds), ``vehicle`` (the
kinematic bicycle and its rate limits), ``state`` (:class:`DriveCommand`, the one
action <-> speed/steer conversion, and :class:`WorldState`), ``randomization`` (domain
randomization and the ``real_robot`` preset) and ``monitor`` (exact penetration checks).
"""
