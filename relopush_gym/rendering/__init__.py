"""Drawing the world.

``render`` (pygame top-down frames, the only pygame user) and ``scene_view``
(:class:`SceneView`: an env's renderers, overlays and pixel observation).
"""
