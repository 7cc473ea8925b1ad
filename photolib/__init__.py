"""photolib: Mikhail (1970), Relative Control for Extraterrestrial Work.

At run time photolib needs numpy only; sympy is used by photolib.symbolic to
derive the conditions and generate photolib.generated.
"""
__version__ = "0.1.0"
