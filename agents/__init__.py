"""agents: evaluation against the expert, RL baselines, demonstrations and the hardware adapter."""
