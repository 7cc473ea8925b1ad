"""The adjustment of a validated project exactly as its file asks: the one run behind the command and the API.

``python -m photolib adjust`` and :func:`photolib.leastsquares` both call
:func:`adjust_project`, so a script cannot silently differ from the command:
the file's ``options`` (datum, max_iterations, tolerance) are honoured, and
approximations are found the paper's way (relative orientation, resections,
intersections, one absolute orientation) only when a photo or a point lacks
them.
"""
from .convert import bundle_datum, to_bundle

__all__ = ["needs_approximations", "adjust_project"]


def needs_approximations(project):
    """True when a photo has no approximate exterior orientation or a point no approximate coordinates."""
    return any(p.exterior is None for p in project.photos) or any(q.approximate is None for q in project.points)


def adjust_project(project, progress=None, stage=None):
    """(BundleResult, start report or None) of the bundle adjustment of ``project`` with its options.

    ``progress(entry)`` is called once per iteration; ``stage(text)`` is told
    the step being computed (for messages naming what failed) and may be None.
    """
    stage = stage or (lambda text: None)
    options = project.options
    stage("setting up the bundle")
    bundle = to_bundle(project)
    start = None
    if needs_approximations(project):
        stage("finding the approximations (relative orientation, resection, intersection, absolute orientation)")
        start = bundle.initial_values()
    stage(f"adjusting {len(project.photos)} photos and {len(project.points)} points")
    result = bundle.adjust(datum=bundle_datum(options["datum"]), max_iterations=options["max_iterations"],
                           tolerance=options["tolerance"], progress=progress)
    return result, start
