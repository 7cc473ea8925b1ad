"""Seeded simulated scenes: the lander's stereo models and the sequential cases, and the photo
missions of the bundle. Imports model/, adjust/, sequential/, simultaneous/; never plots/ or book/.
"""
