"""Sections of ``python -m photolib tour``, one module each (see photolib.commands.tour)."""
