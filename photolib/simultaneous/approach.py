"""The rough start of the bundle: the angle band of observed angles and the approach that adjusts
the network without its shapes before the full adjustment."""
import numpy as np

from ..leastsquares import errors, iterate, layout as adjust_layout, terms as adjust_terms
from ..model.control import ControlError
from . import datum as datum_module
from .shapes import onto_shape, start_values

__all__ = ["needs_approach", "approach_start"]

ANGLE_SIGMAS = 10.0         # an observed angle must be this many sigmas away from 0 and pi ...
ANGLE_FLOOR = 1e-3          # ... and at least this far (radians), observed or exact


def angle_band(sigma=None):
    """Smallest distance (radians) of an angle from 0 and pi that the bundle accepts.

    The cosine-law condition, Eq. (47), F = L12^2 + L13^2 - 2 L12 L13 cos(theta)
    - L23^2, feels the angle through dF/dtheta = 2 L12 L13 sin(theta): at 0
    or pi it loses its sensitivity and A Q A^T vanishes (about 1e-38 at
    theta = pi in floating point, never exactly 0), so the adjustment fails
    later with a misleading singular datum.  Within ANGLE_SIGMAS sigmas of 0
    or pi the observation cannot tell the apex from a point on the line
    (its own error spans the turning point), and below ANGLE_FLOOR (1 mrad;
    sin(theta) ~ 1e-3, a condition number of the weight about 1e6 against a
    right angle) even an exact angle is too weakly conditioned.
    """
    return max(ANGLE_FLOOR, ANGLE_SIGMAS * sigma) if sigma is not None else ANGLE_FLOOR


APPROACH_TOLERANCE = 1e-3       # largest correction (radians, network sizes) that ends the approach
APPROACH_ITERATIONS = 15


def needs_approach(params, terms, strategy):
    """True when the start is rough and something depends on it: shapes, or minimal constraints.

    Rough: the datum analysis at the approximations is not decisive
    (photolib.simultaneous.datum.DatumAnalysis.decisive), i.e. the constraints are far
    from satisfied there.
    """
    minimal = isinstance(strategy, datum_module.MinimalConstraints)
    if not (len(params.shapes) or minimal):
        return False
    layout = adjust_layout.Layout(params, terms)
    lin = adjust_terms.linearize(params, layout, adjust_terms.zero_residuals(layout.terms))
    return not datum_module.analyse(lin, exclude=(datum_module.MinimalConstraints.KIND,)).decisive


def approach_start(params, terms, info, dense=False, tolerance=APPROACH_TOLERANCE,
                   max_iterations=APPROACH_ITERATIONS):
    """(better start, report): the bundle without its shapes and holds, then the shapes fitted anew.

    Spheres and circles fitted to rough approximations (Eq. (50), (53)) can
    hold the adjustment in a wrong minimum: the exact shape conditions pull
    the points onto the first fit.  So the photos and points are first
    adjusted with the photo coordinates and the other control only (inner
    constraints, to ``tolerance``), the shape parameters are then fitted to
    the adjusted points (photolib.simultaneous.shapes.start_values), their points
    moved onto them (:func:`onto_shape`), and the whole adjustment starts from there.  The analysis of the datum is then
    decisive, so that minimal constraints are checked before their first
    solve.  A failed approach leaves the start as it was (``report["error"]``).
    """
    kept = [t for t in terms if t.kind != datum_module.MinimalConstraints.KIND
            and not any(u.kind == "shape" for u in t.unknowns)]
    start = adjust_terms.Parameters(params.photos, params.points, np.zeros((0, 4)), list(params.photo_ids),
                           list(params.point_ids), rotations=params.rotations)
    report = {"ran": True, "iterations": 0, "history": [], "shapes": [], "error": None}
    try:
        approached = iterate.iterate(start, kept, datum_module.InnerConstraints(), max_iterations=max_iterations,
                                 tolerance=tolerance, dense=dense,
                                 describe_singular=datum_module.describe_singular)
        values, report["history"] = approached.parameters, approached.history
    except errors.DivergenceError as error:
        report["error"] = str(error)
        return params, report
    except errors.ConvergenceError as error:            # not there yet, but nearer: go on from the last values
        values, report["history"] = error.parameters, error.history
        report["error"] = str(error)
        if values is None:
            return params, report
    except errors.AdjustmentError as error:
        report["error"] = str(error)
        return params, report
    report["iterations"] = len(report["history"])
    out = params.copy()
    out.photos, out.points, out.rotations = values.photos.copy(), values.points.copy(), values.rotations.copy()
    for s, refs in enumerate(info["shape_refs"]):
        X = np.array([out.photos[n, 3:] if kind == "station" else out.points[n] for kind, n in refs])
        try:
            fitted = start_values(params.shape_kinds[s], X, params.shape_ids[s])
            out.shapes[s, :len(fitted)] = fitted
        except ControlError:
            continue
        report["shapes"].append(params.shape_ids[s])
        onto_shape(out, s, info["shape_refs"])
    return out, report
