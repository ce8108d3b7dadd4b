"""planners.geometry: the car's curves and the collision test, pure and vectorised.

Owns Dubins curves (``dubins``, numba kernels in ``dubins_kernels``), Reeds-Shepp curves
(``reeds_shepp``), the exact oriented-box footprint collision world (``collision``, kernels in
``collision_kernels``) and the one module that touches OMPL (``ompl_adapter``, a cross-check).
Nothing here knows about pushing, graphs or search.
"""
