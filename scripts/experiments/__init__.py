"""Experiment scripts kept apart from the ``relopush`` command.

Each runs as ``python -m scripts.experiments.<name> --help``; docs/architecture.md lists
them and what they measured.
"""
