"""planners: ReloPush, its baselines NPR and MP, Hybrid A*, Dubins geometry and a path tracker."""
