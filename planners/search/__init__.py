"""planners.search: Hybrid A* for the car's reaching motions (and forward-only pushes).

Owns the search settings and outcomes (``config``), the lattice, heuristic and shot helpers
(``support``), the numba kernels (``_astar_kernel``, ``_search_kernels``, ``_grid_kernels``)
and the query object (``hybrid_astar.HybridAStar``). Imports flow config -> support ->
hybrid_astar, no cycle.
"""
