"""The model of the paper's objects, known to both systems: control items and the table of their kinds (kinds.py: the one home of every per-kind fact), passive
omega-phi-kappa rotations, closed-form geometric fits. Imports numpy and photolib.generated only; knows
neither system.
"""
