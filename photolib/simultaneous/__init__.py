"""The simultaneous system, Eq. (26)-(54): the bundle with relative control, its terms, datum and
result, and the approximations (rays, relative orientation, intersection, resection, the
paper's path through the sequential system). Imports model/, adjust/, sequential/,
conditions and generated/; never plots/ or book/.
"""
