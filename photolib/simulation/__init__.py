"""Seeded simulated scenes: the lander's stereo models and the sequential cases (stereo), the photo
missions of the bundle (mission), and the landing site's features that both place, built once (features). Imports model/, adjust/, sequential/, simultaneous/; never plots/ or book/.
"""
