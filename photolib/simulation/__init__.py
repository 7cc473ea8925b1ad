"""Seeded simulated scenes: the lander's stereo models and the sequential cases (stereo), the photo
missions of the bundle (mission), the landing site's features that both place, built once (features),
small convergent networks (networks), a mapping strip (strip) and a BAL problem (bal). Imports model/,
adjust/, sequential/, simultaneous/; never plots/ or book/.
"""
