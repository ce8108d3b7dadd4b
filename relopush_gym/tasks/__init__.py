"""What an episode is asked to do: scenarios, layouts, the paper's instances, learning tasks.

``scenario`` (frozen :class:`Scenario`, :class:`Box`, :class:`Goal`, ``fit_goals``),
``layouts`` (the paper's nominal layouts with jitter; random layouts), ``instances`` (the
paper's instance format, the bundled files in ``data/`` and the one resolver of instance
names), ``learning`` (layouts of the Reach and Push ids) and ``push_geometry`` (pushing
poses: :func:`contact_offset`, goal-fitting shifts, certificate pushes).
"""
