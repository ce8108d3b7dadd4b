"""planners.geometry: the car's curves and the collision test, pure and vectorised.

Owns Dubins curves (``dubins``, numba kernels in ``_dubins_kernels``), Reeds-Shepp curves
(``_reeds_shepp``), the exact oriented-box footprint collision world (``collision``, kernels in
``_collision_kernels``) and the one module that touches OMPL (``ompl_adapter``, a cross-check).
Nothing here knows about pushing, graphs or search.
"""
