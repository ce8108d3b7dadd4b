"""agents.imitation: policies learned from demonstrations (behaviour cloning and DAgger).

Owns the car-relative features of the state observation (``features``), reading Minari
datasets into training arrays (``data``), the typed BC trainer on SB3's
``ActorCriticPolicy`` (``bc``), saving and loading those policies as SB3 PPO zips and running
them through the evaluation harness (``policy``), the expert labeller that re-plans from any
visited state with a plan cache and cost counters (``labeller``) and DAgger (``dagger``).
See docs/imitation.md.
"""
