"""agents.datasets: demonstrations as Minari 0.5 datasets, written without jax.

Owns recording one episode into a Minari ``EpisodeBuffer`` (``recorder``), the per-episode and
per-dataset metadata (``metadata``), crash-safe shards and their merge with Minari's own
``combine_datasets`` (``shards``), expert collection over many episodes with resume
(``collect``) and human teleoperation recorded in the same format (``teleop``). See
docs/imitation.md.
"""
