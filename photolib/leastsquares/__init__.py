"""The least-squares kernel shared by both systems: one error hierarchy (errors) and one linear-algebra
module (linalg) for both engines, unknowns, observations and terms, their
linearization, the grouping and reduction of the bordered normal equations, singularity tests, the
iterations (reduced, and the dense Gauss-Helmert of the sequential system), and the statistics.
Imports model/, conditions and generated/ only; knows no control kind.
"""
