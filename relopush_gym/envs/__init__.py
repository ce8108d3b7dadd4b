"""The Gymnasium environments and everything an episode adds to the simulation.

``relopush_env`` (:class:`ReloPushEnv`, :class:`ReloPushGoalEnv`), ``reach_env``
(:class:`ReloPushReachEnv`, :class:`ReloPushReachGoalEnv`), ``registration`` (the ids and
the entry points that pick the goal-dict variant), ``config`` (:class:`EnvConfig` from the
JSON-able ``gym.make`` kwargs), ``observation``, ``reward``, ``scoring`` (per-step goal
bookkeeping), ``episodes`` (where an episode's scenario comes from) and ``state_source``
(:class:`StateSource`, and :class:`GoalTolerance`: the success test).
"""
