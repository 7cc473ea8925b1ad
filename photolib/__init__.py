"""photolib: Mikhail (1970), Relative Control for Extraterrestrial Work.

At run time photolib needs numpy only; sympy is used by photolib.symbolic to
derive the conditions and generate photolib.generated.

The Python API (photolib.api) is loaded on first use, so that the command
line starts without it::

    import photolib
    adjustment = photolib.adjust(photolib.read_project("examples/surface.json"))
"""
__version__ = "0.1.0"

API = ("read_project", "adjust", "Adjustment")
__all__ = ["__version__", *API]


def __getattr__(name):
    if name in API:
        from . import api
        return getattr(api, name)
    raise AttributeError(f"module 'photolib' has no attribute {name!r}")


def __dir__():
    return sorted(list(globals()) + list(API))
