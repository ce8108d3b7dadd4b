"""planners.relopush: the ReloPush algorithm (Ahn & Mavrogiannis, ICRA 2025).

Owns the pushing poses of a box (``push_poses``), the push-traversability graph
(``push_graph``), prerelocation (``prerelocation``), blocking-object removal (``blockers``),
the episode state and motion builder shared with the baselines (``episode``) and the greedy
planning loop (``planner``: ``GraphPlanner``, ``ReloPushPlanner``). The baselines NPR and MP
(``planners.baselines``) are variations of ``GraphPlanner``.
"""
