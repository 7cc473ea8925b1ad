"""Project and model files: the vocabulary and validated dataclasses, validation that collects every
error, JSON reading with limits, atomic writes, and the conversions to and from the Bundle and the
simulated scenes. Imports model/, simultaneous/, simulation/; never plots/, book/ or matplotlib.
"""
