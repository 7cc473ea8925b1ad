"""One sequential case solved and packaged: the Gauss-Helmert adjustment of its conditions (A v + B dx
+ w = 0 with the weight (A Q A^T)^-1) from the closed-form start, and the CaseResult it returns."""
from dataclasses import dataclass, field
import math

import numpy as np

from .. import conditions
from ..leastsquares.dense import Observations, Term, gauss_helmert
from ..leastsquares.increments import LEVEL_FORMS
from ..model.control import ControlError
from ..model.rotation import rotation_omega, rotation_phi
from .closed_forms import _points, level_from_vertical, model_coordinates

__all__ = ["CaseResult"]


@dataclass
class CaseResult:
    """What one sequential case determines, with its statistics.

    parameters / std   the case's unknowns in the paper's parametrisation (dict name -> value)
    seven              the Eq. (1) parameters the case fixes individually (name -> value)
    rotation           the rotation x' = R x the solution implies (identity when none)
    scale, translation s and C when the case determines them, else None
    residuals          model-coordinate residuals by point id (3,), observed-value residuals by label
    redundancy, sigma0 conditions minus unknowns; a posteriori sqrt(v^T P v / r) (nan when r = 0)
    closed_form        the closed-form values: the solution of the unique case; with redundancy, the
                       initial values (the same closed form applied to all the item's points)
    std_basis          'a priori' (from the model sigma) or 'a posteriori' (unit weights times sigma0)
    """
    case: str
    equations: str
    items: tuple
    parameters: dict
    std: dict
    covariance: np.ndarray
    closed_form: dict
    redundancy: int
    sigma0: float
    std_basis: str
    residuals: dict
    rotation: np.ndarray
    determines: str
    seven: dict = field(default_factory=dict)
    scale: float = None
    translation: np.ndarray = None
    constants: dict = field(default_factory=dict)
    shape_parameters: dict = field(default_factory=dict)
    iterations: int = 0
    conditions: int = 0
    notes: list = field(default_factory=list)

    def apply(self, coordinates):
        """x' = s R x + C with what the case determined (s = 1, C = 0 where it did not)."""
        x = np.asarray(coordinates, dtype=float)
        s = 1.0 if self.scale is None else self.scale
        C = np.zeros(3) if self.translation is None else self.translation
        return s * x @ self.rotation.T + C

    def summary(self):
        lines = [f"{self.case}  [Eq. {self.equations}]  items: {', '.join(self.items)}",
                 f"  determines: {self.determines}"]
        if self.parameters:
            for name, value in self.parameters.items():
                lines.append(f"  {name:>6} = {value: .9f}  +- {self.std.get(name, float('nan')):.3e}")
        else:
            lines.append("  (none of the seven parameters of Eq. (1))")
        s0 = "n/a" if not np.isfinite(self.sigma0) else f"{self.sigma0:.3f}"
        lines.append(f"  conditions {self.conditions}, redundancy {self.redundancy}, sigma0 {s0} "
                     f"(std {self.std_basis}), iterations {self.iterations}")
        lines += [f"  note: {n}" for n in self.notes]
        return "\n".join(lines)


def _names(items):
    return ", ".join(repr(getattr(i, "name", i)) for i in items) or "none"


def _context(case, items):
    return f"{case} with {', '.join(repr(i.name) for i in items)}"


def _adjust(case, equations, items, obs, terms, names, x0, determines, closed_form,
            rotation_of, extra_names=(), **fields):
    """Run the adjustment of one case and package its CaseResult."""
    names = list(names) + list(extra_names)
    # the levelling (omega, phi) is stepped as a local increment: regular at phi = +-90 degrees too
    level = names[:2] == ["omega", "phi"] and bool(terms) and all(t.name in LEVEL_FORMS for t in terms)
    adj = gauss_helmert(terms, x0, obs, names=names, context=_context(case, items),
                        rotation=(0, 1) if level else None)
    x, cov = adj.parameters, adj.covariance
    a_priori = obs.sigma is not None
    factor = 1.0 if a_priori else (adj.sigma0 if adj.redundancy > 0 else float("nan"))
    n = len(names) - len(extra_names)
    params = {nm: float(x[k]) for k, nm in enumerate(names[:n])}
    std = {nm: float(math.sqrt(max(cov[k, k], 0.0)) * factor) for k, nm in enumerate(names[:n])}
    result = CaseResult(
        case=case, equations=equations, items=tuple(i.name for i in items), parameters=params, std=std,
        covariance=cov[:n, :n] * factor ** 2, closed_form=closed_form, redundancy=adj.redundancy,
        sigma0=adj.sigma0, std_basis="a priori" if a_priori else "a posteriori",
        residuals=obs.residuals(adj.residuals), rotation=rotation_of(params), determines=determines,
        iterations=adj.iterations, conditions=adj.conditions, **fields)
    if level and abs(abs(x[1]) - math.pi / 2) < 1e-3:
        result.notes.append("phi = +-90 degrees: the model is levelled, but omega has no effect there (the "
                            "levelling was stepped as R <- R(dtheta) R0); see the rotation")
    return result, adj


def repeat_terms(name, item, idx, orientation, extra=None):
    """Term over the paper's instance pattern of ``name`` for an item's point indices (n, 3)."""
    inst = conditions.instances(name, len(idx))
    blocks = {b: ("points", idx[inst[:, k]]) for k, b in enumerate(conditions.point_blocks(name))}
    blocks["orientation"] = ("vector", orientation)
    blocks.update(extra or {})
    return Term(name, item, blocks)


def levelling_result(case, equations, items, obs, terms, vertical, up, determines, notes=()):
    omega, phi = level_from_vertical(vertical, up)
    result, _ = _adjust(case, equations, items, obs, terms, ["omega", "phi"], [omega, phi], determines,
                        {"omega": omega, "phi": phi},
                        lambda p: rotation_phi(p["phi"]) @ rotation_omega(p["omega"]))
    result.seven = dict(result.parameters)
    result.notes += list(notes)
    return result


def levelled(case, equations, condition, items, model_data, vertical, up):
    """The model levelled by ``items``, each giving the condition ``condition`` on its points:
    omega and phi from ``vertical``, then adjusted (``model_data``: lookup, sigma, cameras)."""
    obs = Observations(*model_data)
    terms = [repeat_terms(condition, item, obs.points(item.points, item), [("x", 0), ("x", 1)]) for item in items]
    return levelling_result(case, equations, items, obs, terms, vertical, up,
                            "omega and phi: the model is levelled (kappa, s, C stay free)")


def pairwise_vertical(directions, labels, noise, what):
    """The vertical as the cross product of the most nearly perpendicular pair of horizontal directions."""
    best = None
    for i in range(len(directions)):
        for j in range(i + 1, len(directions)):
            c = np.cross(directions[i], directions[j])
            tol = 1e-9 + 4.0 * math.hypot(noise[i], noise[j])
            if best is None or np.linalg.norm(c) - tol > best[0]:
                best = (np.linalg.norm(c) - tol, c, i, j)
    if best is None or best[0] <= 0:
        names = ", ".join(repr(n) for n in labels)
        raise ControlError(f"{what} {names} are parallel (within the noise): they cannot level the model; "
                           "give two that are not parallel")
    return best[1]


def _nothing(case, equations, item, make_terms, sigma, model, determines):
    """A case without unknowns: the conditions only adjust (test) the model coordinates."""
    lookup, sigma, cams = model_coordinates(model, sigma)
    obs = Observations(lookup, sigma, cams)
    result, _ = _adjust(case, equations, [item], obs, make_terms(obs, lookup), [], np.zeros(0), determines, {},
                        lambda p: np.eye(3))
    return result


def model_test(case, equations, item, condition, fit, sigma, model, determines):
    """A case whose item only tests the model: ``fit`` checks its points (naming the item), then its
    ``condition`` over the item's points is adjusted without unknowns (:func:`_nothing`)."""
    def terms(obs, lookup):
        fit(_points(lookup, item), item, obs.sigma)
        return [Term(condition, item, pattern_blocks(condition, obs.points(item.points, item)))]
    return _nothing(case, equations, item, terms, sigma, model, determines)


def pattern_blocks(name, idx):
    inst = conditions.instances(name, len(idx))
    return {b: ("points", idx[inst[:, k]]) for k, b in enumerate(conditions.point_blocks(name))}
