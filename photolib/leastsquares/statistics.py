"""Statistics of an adjustment: variance factor, redundancy numbers, data snooping.

After the iterations (photolib.leastsquares.iterate) the observations l, with
cofactor (variance) matrix Q_ll (a priori variance factor sigma0^2 = 1:
the standard deviations are absolute), have residuals v and

* the a posteriori variance factor s0^2 = v^T P v / r with the redundancy
  r = n - u + c (condition rows with observations, unknowns, constraint
  rows including the datum constraints), and its chi-square test
  r s0^2 ~ chi^2(r);
* the cofactor matrix of the unknowns Q_xx, blocks of the inverse of the
  bordered normal matrix (so the constraints and the datum are in it);
* for each condition instance A v + B dx + w = 0 with W = (A Q A^T)^-1 and
  h = B Q_xx B^T: Q_vv = Q A^T W (W^-1 - h) W A Q, the redundancy numbers
  r_i = (Q_vv P)_ii, which sum to r;
* Baarda's data snooping: w_i = v_i / sigma_v_i (a priori), flagged when
  |w_i| exceeds the critical value of the level alpha0, and the minimal
  detectable bias MDB_i = delta0 sigma_i / sqrt(r_i) with
  delta0 = z(1 - alpha0/2) + z(beta0).

This covers photo coordinates, observed distances and angles, observed
coordinates and any other observed condition alike.  The chi-square
distribution is computed here (no scipy): the regularized incomplete gamma
function by its series and continued fraction, its inverse by bisection.
"""
from dataclasses import dataclass, field
import math
from statistics import NormalDist

import numpy as np

from .. import conditions

__all__ = ["condition_counts", "a_posteriori_sigma0", "gamma_p", "chi2_cdf", "chi2_quantile", "normal_quantile", "VarianceTest", "variance_test",
    "ObservationStatistics", "Statistics", "compute", "noncentrality"]


# ----------------------------------------------------------------------------
# redundancy and sigma0


def condition_counts(lin, global_rows):
    """(n, u, c): observed condition rows, unknowns, constraint rows (datum rows included); r = n - u + c."""
    n = sum(lt.F.size for lt in lin.terms if lt.W is not None)
    c = sum(lt.F.size for lt in lin.terms if lt.W is None) + sum(g.n_rows for g in global_rows)
    return n, lin.parameters.n_unknowns, c


def a_posteriori_sigma0(vtpv, redundancy):
    """s0 = sqrt(v^T P v / r), nan when the redundancy r is not positive."""
    return math.sqrt(vtpv / redundancy) if redundancy > 0 else float("nan")


# ----------------------------------------------------------------------------
# distributions


def gamma_p(a, x):
    """Regularized lower incomplete gamma function P(a, x) (series or continued fraction)."""
    if a <= 0:
        raise ValueError(f"gamma_p: a must be positive, got {a}")
    if x <= 0:
        return 0.0
    log_front = a * math.log(x) - x - math.lgamma(a)
    if x < a + 1.0:
        term = total = 1.0 / a
        n = a
        for _ in range(100000):
            n += 1.0
            term *= x / n
            total += term
            if abs(term) < abs(total) * 1e-16:
                break
        return min(1.0, math.exp(log_front) * total)
    # continued fraction for Q(a, x) (modified Lentz)
    tiny = 1e-300
    b = x + 1.0 - a
    c = 1.0 / tiny
    d = 1.0 / b
    h = d
    for i in range(1, 100000):
        an = -i * (i - a)
        b += 2.0
        d = an * d + b
        d = tiny if abs(d) < tiny else d
        c = b + an / c
        c = tiny if abs(c) < tiny else c
        d = 1.0 / d
        delta = d * c
        h *= delta
        if abs(delta - 1.0) < 1e-16:
            break
    return max(0.0, 1.0 - math.exp(log_front) * h)


def chi2_cdf(x, dof):
    """P(X <= x) for X ~ chi^2(dof)."""
    return gamma_p(dof / 2.0, x / 2.0)


def normal_quantile(p):
    """Quantile of the standard normal distribution (statistics.NormalDist)."""
    return NormalDist().inv_cdf(p)


def _wilson_hilferty(p, dof):
    z = normal_quantile(p)
    h = 2.0 / (9.0 * dof)
    return dof * max(1.0 - h + z * math.sqrt(h), 0.0) ** 3


def chi2_quantile(p, dof):
    """x with chi2_cdf(x, dof) = p, by bisection on the exact distribution function.

    Above dof = 20000 the Wilson-Hilferty approximation (relative error
    below 1e-6 there) is returned instead.
    """
    if not 0.0 < p < 1.0:
        raise ValueError(f"chi2_quantile: p must lie in (0, 1), got {p}")
    if dof <= 0:
        raise ValueError(f"chi2_quantile: degrees of freedom must be positive, got {dof}")
    if dof > 20000:
        return _wilson_hilferty(p, dof)
    lo, hi = 0.0, max(1.0, 2.0 * _wilson_hilferty(p, dof) + 10.0)
    while chi2_cdf(hi, dof) < p:
        hi *= 2.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if chi2_cdf(mid, dof) < p:
            lo = mid
        else:
            hi = mid
        if hi - lo <= 1e-13 * max(1.0, hi):
            break
    return 0.5 * (lo + hi)


def noncentrality(alpha0=0.001, beta0=0.80):
    """Baarda's delta0 = z(1 - alpha0/2) + z(beta0): bias (in sigma_v) found with power beta0."""
    return normal_quantile(1.0 - alpha0 / 2.0) + normal_quantile(beta0)


# ----------------------------------------------------------------------------
# the variance factor


@dataclass
class VarianceTest:
    """Two-sided chi-square test of the a posteriori variance factor against sigma0 = 1."""
    sigma0: float
    redundancy: int
    statistic: float              # r s0^2 = v^T P v
    lower: float
    upper: float
    alpha: float

    @property
    def passed(self):
        return self.lower <= self.statistic <= self.upper

    def __str__(self):
        verdict = "accepted" if self.passed else "REJECTED"
        return (f"variance factor s0 = {self.sigma0:.4f} (r = {self.redundancy}): v'Pv = {self.statistic:.2f} "
                f"in [{self.lower:.2f}, {self.upper:.2f}] at alpha = {self.alpha}: {verdict}")


def variance_test(vtpv, redundancy, alpha=0.05):
    """VarianceTest of v^T P v with ``redundancy`` degrees of freedom."""
    if redundancy <= 0:
        return VarianceTest(float("nan"), int(redundancy), float(vtpv), float("nan"), float("nan"), alpha)
    return VarianceTest(a_posteriori_sigma0(vtpv, redundancy), int(redundancy), float(vtpv),
                        chi2_quantile(alpha / 2.0, redundancy), chi2_quantile(1.0 - alpha / 2.0, redundancy),
                        alpha)


# ----------------------------------------------------------------------------
# per-observation statistics


@dataclass
class ObservationStatistics:
    """Residuals and reliability of one kind of observation (one term of the adjustment).

    Arrays are (N, k): N instances (``labels``), k observed components
    (``components``, e.g. ("x", "y") for photo coordinates).
    """
    kind: str
    condition: str
    labels: list
    components: tuple
    observed: np.ndarray
    sigma: np.ndarray
    residuals: np.ndarray
    redundancy_numbers: np.ndarray
    w: np.ndarray
    mdb: np.ndarray

    def flagged(self, critical):
        """(instance, component) index pairs with |w| above ``critical``."""
        return list(zip(*np.nonzero(np.abs(self.w) > critical)))


@dataclass
class Statistics:
    """The statistics of an adjustment (see the module docstring)."""
    redundancy: int
    vtpv: float
    variance: VarianceTest
    observations: list            # ObservationStatistics per observed term
    alpha0: float
    beta0: float
    critical_w: float = field(init=False)
    delta0: float = field(init=False)

    def __post_init__(self):
        self.critical_w = normal_quantile(1.0 - self.alpha0 / 2.0)
        self.delta0 = noncentrality(self.alpha0, self.beta0)

    @property
    def sigma0(self):
        return self.variance.sigma0

    @property
    def redundancy_number_sum(self):
        return float(sum(o.redundancy_numbers.sum() for o in self.observations))

    def table(self):
        """Every observed component as flat arrays: kind, label, component, residual, sigma, r, w, mdb."""
        out = {k: [] for k in ("kind", "label", "component", "residual", "sigma", "redundancy_number", "w", "mdb")}
        for o in self.observations:
            n, k = o.residuals.shape
            out["kind"] += [o.kind] * (n * k)
            out["label"] += [lab for lab in o.labels for _ in range(k)]
            out["component"] += list(o.components) * n
            for key, arr in (("residual", o.residuals), ("sigma", o.sigma), ("redundancy_number",
                             o.redundancy_numbers), ("w", o.w), ("mdb", o.mdb)):
                out[key].append(arr.reshape(-1))
        for key in ("residual", "sigma", "redundancy_number", "w", "mdb"):
            out[key] = np.concatenate(out[key]) if out[key] else np.zeros(0)
        return out

    def flagged(self):
        """Observations whose |w| exceeds the critical value, largest first: (kind, label, component, w)."""
        rows = []
        for o in self.observations:
            for i, c in o.flagged(self.critical_w):
                rows.append((o.kind, o.labels[i], o.components[c], float(o.w[i, c])))
        return sorted(rows, key=lambda r: -abs(r[3]))

    def largest(self):
        """The observation with the largest |w|: (kind, label, component, w)."""
        best = None
        for o in self.observations:
            if o.w.size:
                i, c = np.unravel_index(np.argmax(np.abs(o.w)), o.w.shape)
                if best is None or abs(o.w[i, c]) > abs(best[3]):
                    best = (o.kind, o.labels[i], o.components[c], float(o.w[i, c]))
        return best


def _components(term):
    spec = conditions.spec(term.name)
    names = []
    for arg, (block, role, size) in zip(term.arguments, spec["blocks"]):
        if role == "observation" and arg.sigma is not None:
            every = ["x", "y"] if block == "photo_coordinates" and size == 2 else \
                [block] if size == 1 else [f"{block}[{k}]" for k in range(size)]
            names += [every[k] for k in arg.columns(term.n)]
    return tuple(names)


def _observed_values(term):
    return np.concatenate([a.observed_values(term.n) for a in term.observed if a.sigma is not None], axis=1)


def _condition_cofactors(lt, layout, solution):
    """h = B Q_xx B^T (N, r, r) of each instance of a linearized term, from the cofactor blocks it touches.

    Pairs of unknown blocks (a, b) and (b, a) give transposed products: each is formed once.
    """
    refs = [layout.ref(u) for u in lt.term.unknowns]
    h = 0.0
    for a, (ra, Ja) in enumerate(zip(refs, lt.J)):
        for b in range(a, len(refs)):
            product = Ja @ solution.cofactor(ra, refs[b]) @ np.swapaxes(lt.J[b], 1, 2)
            h = h + (product if a == b else product + np.swapaxes(product, 1, 2))
    return h


def compute(iteration, alpha=0.05, alpha0=0.001, beta0=0.80):
    """Statistics of an :class:`~photolib.leastsquares.iterate.IterationResult`.

    Needs the cofactors Q_xx of the last solution (per group, from the
    reduced system); the cost grows with the number of observations times
    the number of photos observing each point.
    """
    lin, solution, residuals = iteration.linearization, iteration.solution, iteration.residuals
    L = lin.layout
    groups, vtpv = [], 0.0
    for lt, v in zip(lin.terms, residuals):
        if lt.W is None:
            continue
        h = _condition_cofactors(lt, L, solution)
        WAQ = lt.W @ (lt.A * lt.Q[:, None, :])                    # (N, r, n_l)
        middle = np.linalg.inv(lt.W) - h
        Qvv_diag = np.sum(WAQ * (middle @ WAQ), axis=1)           # the diagonal of each instance's block
        sigma = np.sqrt(lt.Q)
        r = Qvv_diag / lt.Q
        with np.errstate(divide="ignore", invalid="ignore"):
            w = np.where(Qvv_diag > 0, v / np.sqrt(np.maximum(Qvv_diag, 1e-300)), 0.0)
            mdb = np.where(r > 1e-12, noncentrality(alpha0, beta0) * sigma / np.sqrt(np.maximum(r, 1e-300)), np.inf)
        vtpv += float(np.sum(v ** 2 / lt.Q))
        groups.append(ObservationStatistics(lt.term.kind or lt.term.name, lt.term.name, lt.term.labels,
                                            _components(lt.term), _observed_values(lt.term), sigma, v, r, w, mdb))
    n_rows, n_unknowns, c_rows = condition_counts(lin, iteration.global_rows)
    redundancy = n_rows - n_unknowns + c_rows
    return Statistics(redundancy, vtpv, variance_test(vtpv, redundancy, alpha), groups, alpha0, beta0)
