"""The notebooks' figure helpers, chapter by chapter (10-12, 13-15, 20-23), and the exercises' answer checks.
Drawing and formatting for the book only, imported by the notebooks alone: no decomposition, solve, least
squares, simulation or solver run here (the numerics are in sequential/, simultaneous/, simulation/ and
adjust/, which the notebooks call). May import model/, leastsquares/ and plots/ (tests/test_architecture.py).
"""
