"""Thin command-line entry points; ``relopush`` dispatches to them (see :mod:`scripts.cli`)."""
