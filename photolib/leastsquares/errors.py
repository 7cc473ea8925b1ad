"""The errors of the least-squares kernel, shared by both systems.

One hierarchy: an :class:`AdjustmentError` (a ValueError) is raised when an adjustment cannot go on, by
the bundle's reduced kernel and by the sequential system's dense Gauss-Helmert alike; the message names
the items involved (photos, points, control items) and what is wrong::

    AdjustmentError
     +-- InputError                 bad input: NaN, a non-positive standard deviation, ...
     +-- SingularSystemError        singular normal equations
     |    +-- ConstraintConflictError   constraints that repeat or contradict each other
     +-- ConvergenceError           no convergence within the iteration limit
     |    +-- DivergenceError          the corrections grew beyond any sensible size
     +-- NotDeterminedError         the control does not determine the parameters asked for

Imports nothing of photolib.
"""


class AdjustmentError(ValueError):
    """The adjustment cannot go on; the message names the item and what is wrong."""


class InputError(AdjustmentError):
    """Bad input: NaN, a non-positive standard deviation, an unobserved point, ..."""


class SingularSystemError(AdjustmentError):
    """A group of points or the reduced normal equations are singular."""


class ConstraintConflictError(SingularSystemError):
    """Constraints that are redundant or contradict each other (rank-deficient C)."""


class ConvergenceError(AdjustmentError):
    """No convergence within the iteration limit; ``history`` holds the iterations.

    ``parameters``: the values after the last iteration (None when unknown).
    """

    def __init__(self, message, history=(), parameters=None):
        super().__init__(message)
        self.history = list(history)
        self.parameters = parameters


class DivergenceError(ConvergenceError):
    """The corrections grew beyond any sensible size, or became NaN."""


class NotDeterminedError(AdjustmentError):
    """The control does not determine the parameters asked for (singular normal equations)."""
