"""Preconditioned conjugate gradients on the reduced camera system (networks of many photos).

After the elimination of the groups (photolib.leastsquares.reduction) the photo
corrections y and the global multipliers k solve the bordered reduced system::

    [ S  C^T ] [y]   [b]
    [ C   0  ] [k] = [c],      S = N_yy - sum_g K_g^T M_g^-1 K_g,

C the global constraint rows on the photos (minimal constraints, camera
control).  For thousands of photos S is not formed: :class:`ReducedOperator`
gives the products S v from the stored per-group blocks, as the iterative
Schur complement of Ceres does, and the 6 x 6 diagonal blocks of S, the
block-Jacobi preconditioner P.

:func:`projected_pcg` is conjugate gradients on the null space of C
(Gould, Hribar and Nocedal 2001, "On the solution of equality constrained
quadratic programming problems arising in optimization"): start at
y0 = P^-1 C^T G^-1 c (G = C P^-1 C^T, so C y0 = c), and precondition every
residual r = S y - b by the projection in the P^-1 metric::

    g = P^-1 r - P^-1 C^T G^-1 C P^-1 r,       C g = 0,

so every step stays on C y = c.  The part of r along C^T is taken out at every
step (r <- r - C^T G^-1 C P^-1 r, accumulated in k), so that round-off does not
grow with it; at convergence S y + C^T k = b.  The method needs the block of the multipliers
to be zero after the elimination, i.e. no global row on points or shapes
(inner constraints on the points are global rows on the points: those
networks use the dense reduced solve).  Numpy only.
"""
import numpy as np

from .errors import ConvergenceError, SingularSystemError

__all__ = ["CLUSTER", "ReducedOperator", "TridiagonalPreconditioner", "projected_pcg", "preconditioner"]


#: photos per cluster of the block-tridiagonal preconditioner
CLUSTER = 16


def _batched(M, v):
    return (M @ v[..., None])[..., 0]


class ReducedOperator:
    """Products S v and the diagonal blocks of S = N_yy - sum_g K_g^T M_g^-1 K_g, never forming S.

    ``normal`` the assembled photo block N_yy (6P x 6P, the photos only);
    ``eliminations`` the eliminated classes of groups with their K, X = M^-1 K
    and reduced addresses (the dummy photo P at 6P..6P+5 pads the slots);
    ``n_photos`` P.
    """

    def __init__(self, normal, eliminations, n_photos):
        self.n_photos = n_photos
        self.n = 6 * n_photos
        blocks = normal.reshape(n_photos, 6, n_photos, 6).transpose(0, 2, 1, 3)
        self.rows, self.cols = np.nonzero(np.abs(blocks).sum(axis=(2, 3)) > 0)
        self.normal_blocks = blocks[self.rows, self.cols]          # the non-zero 6 x 6 blocks of N_yy
        self.eliminations = eliminations

    def matvec(self, v):
        """S v for v (6P,)."""
        P1 = self.n_photos + 1
        out = np.zeros((P1, 6))
        if len(self.rows):
            np.add.at(out, self.rows, _batched(self.normal_blocks, v.reshape(-1, 6)[self.cols]))
        padded = np.concatenate([v, np.zeros(6)])                   # the dummy photo: zero
        coupled = np.zeros(6 * P1)
        for e in self.eliminations:
            u = _batched(e.X, padded[e.addr])                       # M^-1 K v of each group
            coupled += np.bincount(e.addr.reshape(-1), _batched(np.swapaxes(e.K, 1, 2), u).reshape(-1),
                                   minlength=6 * P1)
        return (out.reshape(-1) - coupled)[:self.n]

    def diagonal_blocks(self):
        """The 6 x 6 diagonal blocks of S (P, 6, 6)."""
        P1 = self.n_photos + 1
        out = np.zeros((P1, 36))
        diagonal = self.rows == self.cols
        out[self.rows[diagonal]] += self.normal_blocks[diagonal].reshape(-1, 36)
        for e in self.eliminations:
            n, d, w = len(e.groups), e.d, e.w
            K, X = e.K.reshape(n, d, w, 6), e.X.reshape(n, d, w, 6)
            blocks = np.einsum("ndwi,ndwj->nwij", K, X).reshape(n * w, 36)
            photo = e.addr[:, ::6] // 6                               # (n, w) photo of each slot
            for c in range(36):
                out[:, c] -= np.bincount(photo.reshape(-1), blocks[:, c], minlength=P1)
        return out[:self.n_photos].reshape(-1, 6, 6)


    def cluster_tridiagonal(self, C, cluster=CLUSTER):
        """The block-tridiagonal part of S + C^T Omega C over clusters of ``cluster`` consecutive photos: (D, E),
        D (n, m, m) the diagonal and E (n, m, m) the upper blocks (E[i] couples clusters i and i + 1),
        m = 6 cluster; the photos of the last cluster padded with identity rows."""
        P, c = self.n_photos, cluster
        nc = -(-P // c)
        m = 6 * c
        T = np.zeros(nc * 2 * m * m)
        i, j = np.arange(6)[:, None], np.arange(6)[None, :]

        def put(k, l, blocks):
            """Add blocks (N, 6, 6) at photos (k, l), k <= l; their transposes at (l, k) inside a cluster."""
            ck, cl = k // c, l // c
            near = cl - ck <= 1
            k, l, ck, cl, blocks = k[near], l[near], ck[near], cl[near], blocks[near]
            base = (ck * 2 + (cl - ck)) * m * m
            rows, cols = 6 * (k % c), 6 * (l % c)
            flat = base[:, None, None] + (rows[:, None, None] + i) * m + cols[:, None, None] + j
            T[:] += np.bincount(flat.reshape(-1), blocks.reshape(-1), minlength=len(T))
            mirror = (ck == cl) & (k != l)
            if mirror.any():
                flat = (base[mirror, None, None] + (cols[mirror, None, None] + i) * m + rows[mirror, None, None] + j)
                T[:] += np.bincount(flat.reshape(-1), np.swapaxes(blocks[mirror], 1, 2).reshape(-1), minlength=len(T))

        upper = self.rows <= self.cols
        put(self.rows[upper], self.cols[upper], self.normal_blocks[upper])
        for e in self.eliminations:
            n, d, w = len(e.groups), e.d, e.w
            a, b = np.triu_indices(w)
            K, X = e.K.reshape(n, d, w, 6), e.X.reshape(n, d, w, 6)
            photo = e.addr[:, ::6] // 6
            k, l = photo[:, a].reshape(-1), photo[:, b].reshape(-1)
            real = (k < P) & (l < P)
            blocks = (K[:, :, a].transpose(0, 2, 3, 1) @ X[:, :, b].transpose(0, 2, 1, 3)).reshape(-1, 6, 6)
            put(k[real], l[real], -blocks[real])
        T = T.reshape(nc, 2, m, m)
        D, E = T[:, 0].copy(), T[:, 1].copy()
        for row in np.asarray(C, dtype=float).reshape(-1, self.n):
            # + omega c^T c of each constraint row inside the band: S alone is singular (the datum defect)
            cols = np.flatnonzero(row)
            cc, at = cols // m, cols % m
            weight = np.max(D[cc, at, at]) / float(row @ row)
            for x, (cx, ax) in enumerate(zip(cc, at)):
                for y, (cy, ay) in enumerate(zip(cc, at)):
                    if cx == cy:
                        D[cx, ax, ay] += weight * row[cols[x]] * row[cols[y]]
                    elif cy == cx + 1:
                        E[cx, ax, ay] += weight * row[cols[x]] * row[cols[y]]
        missing = np.arange(P, nc * c)
        for p in missing:
            D[-1, 6 * (p % c) + np.arange(6), 6 * (p % c) + np.arange(6)] = 1.0
        return D, E


class TridiagonalPreconditioner:
    """P^-1 r for the block-tridiagonal P = [D_0 E_0; E_0^T D_1 E_1; ...]: P = U^T U with U upper block
    bidiagonal, U_ii = L_i^T (L_i L_i^T = D_i - W_(i-1)^T W_(i-1)), U_i,i+1 = W_i = L_i^-1 E_i.
    Raises numpy.linalg.LinAlgError when P is not positive definite."""

    def __init__(self, D, E, n):
        self.n = n
        s = 1.0 / np.sqrt(np.abs(np.einsum("nii->ni", D)))           # Jacobi scaling: unit-free factors
        self.s = s
        D = D * s[:, :, None] * s[:, None, :]
        E = E * s[:, :, None] * np.roll(s, -1, axis=0)[:, None, :]
        self.Linv, self.W = [], []
        current = D[0]
        for k in range(len(D)):
            L = np.linalg.cholesky(current)
            Linv = np.linalg.inv(L)
            self.Linv.append(Linv)
            if k + 1 < len(D):
                W = Linv @ E[k]
                self.W.append(W)
                current = D[k + 1] - W.T @ W

    def __call__(self, r):
        nc, m = len(self.Linv), self.s.shape[1]
        rr = np.zeros(nc * m)
        rr[:self.n] = r
        rr = rr.reshape(nc, m) * self.s
        z = np.empty_like(rr)
        for k in range(nc):
            z[k] = self.Linv[k] @ (rr[k] - (self.W[k - 1].T @ z[k - 1] if k else 0.0))
        x = np.empty_like(rr)
        for k in reversed(range(nc)):
            x[k] = self.Linv[k].T @ (z[k] - (self.W[k] @ x[k + 1] if k + 1 < nc else 0.0))
        return (x * self.s).reshape(-1)[:self.n]


def _block_inverse(blocks, what="photo"):
    """Inverses of the 6 x 6 preconditioner blocks through their Jacobi scaling (unit-free)."""
    d = np.einsum("nii->ni", blocks)
    bad = ~np.all(d > 0, axis=1)
    if bad.any():
        raise SingularSystemError(f"the reduced normal equations are singular: {what} {int(np.flatnonzero(bad)[0])} "
                                  "has a parameter that no observation determines")
    s = 1.0 / np.sqrt(d)
    return np.linalg.inv(blocks * s[:, :, None] * s[:, None, :]) * s[:, :, None] * s[:, None, :]


def projected_pcg(matvec, preconditioner, C, b, c, rtol=1e-10, max_iterations=None, refinements=2):
    """(y, k, iterations) of the bordered system [S C^T; C 0] [y; k] = [b; c] (module docstring).

    ``matvec`` v -> S v; ``preconditioner`` the 6 x 6 diagonal blocks of S
    (P, 6, 6: block Jacobi) or a function r -> P^-1 r; ``C`` (m, 6P) the constraint rows, ``c`` (m,) their right-hand
    side.  Each pass stops when the preconditioned projected residual r^T g
    has fallen by rtol^2; up to ``refinements`` passes on the residual of the
    bordered system follow (iterative refinement: the projection loses digits
    when S is badly scaled).  Raises SingularSystemError on a direction of
    non-positive curvature (S singular on the null space of C) and
    ConvergenceError when ``max_iterations`` (default: the number of
    unknowns, at least 100) do not suffice in a pass.
    """
    if callable(preconditioner):
        apply = preconditioner
    else:
        inverse = _block_inverse(preconditioner)

        def apply(r):
            return _batched(inverse, r.reshape(-1, 6)).reshape(-1)
    n = len(b)
    C = np.asarray(C, dtype=float).reshape(-1, n)
    system = _Projection(apply, C)
    limit = max_iterations if max_iterations is not None else max(100, n)
    y, k, iterations, target = _pass(matvec, system, b, c, rtol, None, limit)
    for _ in range(refinements):                 # the same absolute target; a pass that stalls ends them
        rb, rc = b - matvec(y) - C.T @ k, c - C @ y
        dy, dk, more, _ = _pass(matvec, system, rb, rc, rtol, target, limit)
        if more == 0:
            break
        y, k, iterations = y + dy, k + dk, iterations + more
    return y, k, iterations


class _Projection:
    """P^-1 (the block-Jacobi preconditioner), P^-1 C^T and G = C P^-1 C^T of the projection."""

    def __init__(self, apply, C):
        self.apply, self.C = apply, C
        self.PC = np.column_stack([self.apply(row) for row in C]) if len(C) else np.zeros((C.shape[1], 0))
        self.G = C @ self.PC
        if len(C):
            d = np.sqrt(np.abs(np.diag(self.G)))
            condition = np.linalg.cond(self.G / np.outer(d, d)) if np.all(d > 0) else np.inf
            if not condition < 1e12:
                raise SingularSystemError("the global constraint rows on the photos are dependent "
                                          f"(C P^-1 C^T has condition {condition:.1e})")

    def project(self, r):
        """(g, v): the projected preconditioned residual g = P^-1 (r - C^T v), v = G^-1 C P^-1 r."""
        z = self.apply(r)
        if not len(self.C):
            return z, np.zeros(0)
        v = np.linalg.solve(self.G, self.C @ z)
        return z - self.PC @ v, v

    def multipliers(self, r):
        return -np.linalg.solve(self.G, self.PC.T @ r) if len(self.C) else np.zeros(0)

    def start(self, c):
        return self.PC @ np.linalg.solve(self.G, c) if len(self.C) else np.zeros(self.C.shape[1])


def _pass(matvec, system, b, c, rtol, target, limit):
    """(dy, dk, iterations, target): one run of the projected conjugate gradients from y0 = P^-1 C^T G^-1 c,
    until r^T g is below ``target`` (None: rtol^2 of its start; then an unmet limit is an error,
    else the pass ends there)."""
    y = system.start(c)
    r = matvec(y) - b
    g, v = system.project(r)
    r, k = r - system.C.T @ v, -v                # r = S y - b + C^T k: its part along C^T removed (Gould et al.)
    rg = float(r @ g)
    strict = target is None
    target = rtol ** 2 * rg if strict else target
    step = -g
    iterations = 0
    while rg > target and rg > 0:
        if iterations >= limit:
            if not strict:
                break
            raise ConvergenceError(f"the conjugate gradients on the reduced camera system did not converge in "
                                   f"{limit} iterations (residual {np.sqrt(rg / target) * rtol:.1e} of the start)")
        q = matvec(step)
        curvature = float(step @ q)
        if not curvature > 0:
            raise SingularSystemError("the reduced normal equations are singular: the conjugate gradients found a "
                                      "direction of zero curvature (a datum defect or an undetermined photo)")
        alpha = rg / curvature
        y = y + alpha * step
        r = r + alpha * q
        g, v = system.project(r)
        r, k = r - system.C.T @ v, k - v
        rg, previous = float(r @ g), rg
        step = -g + (rg / previous) * step
        iterations += 1
    return y, k + system.multipliers(r), iterations, target


def preconditioner(operator, C):
    """The block-tridiagonal preconditioner over clusters of photos (exact for a strip whose photos are
    numbered along it), or block Jacobi when that part of S is not positive definite."""
    try:
        return TridiagonalPreconditioner(*operator.cluster_tridiagonal(C), operator.n)
    except np.linalg.LinAlgError:
        return operator.diagonal_blocks()
