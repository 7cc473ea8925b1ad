"""The sequential system, Eq. (1)-(25): absolute orientation of a stereo model case by case and in
general, the determinability of the seven parameters, the paper's claims. Imports model/,
adjust/, conditions and generated/; never plots/ or book/.
"""
