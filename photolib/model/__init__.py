"""The model of the paper's objects, known to both systems: control items and their kinds, passive
omega-phi-kappa rotations, closed-form geometric fits. Imports numpy and photolib.generated only; knows
neither system.
"""
