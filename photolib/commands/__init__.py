"""Subcommands of ``python -m photolib``; one module each (see photolib.cli)."""
