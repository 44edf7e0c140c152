"""Quadratic-consistent SPH gradients: the per-particle weights of ``physics.correction_order = 2``.

Taylor's expansion f_j - f_i = grad f . d + 1/2 d.H.d (d = x_j - x_i) is tested with psi = (h grad_i W_ij,
W_ij d_a d_b / h^2), which gives one linear system per particle, M c = r, for the gradient and the Hessian
together (the finite-particle idea of Liu & Liu 2005 and Zhang & Batra 2004, with the kernel gradient as the
first-order test function so that the interior of a regular lattice keeps the Bonet & Lok 1999 weights).
Only the gradient rows of M^-1 are needed: the corrected gradient weight of a pair is
G_ij = kgc_i grad_i W_ij + kgq_i W_ij q(d), q(d) the D(D+1)/2 products d_a d_b (a <= b).
docs/physics.md section 4.
"""

from __future__ import annotations

from numba import njit


@njit(cache=True)
def _gradient_rows_of_inverse(M, n, D, w, out):
    """out[b, k] = (M[:n, :n]^-1)[b, k] for b < D (Gauss-Jordan on M^T with partial pivoting, in w).

    Returns False, leaving ``out`` undefined, when a pivot falls below 1e-10 of the largest entry
    (too few or collinear neighbours)."""
    scale = 0.0
    for r in range(n):
        for c in range(n):
            w[r, c] = M[c, r]
            scale = max(scale, abs(M[c, r]))
        for c in range(D):
            w[r, n + c] = 1.0 if r == c else 0.0
    if scale == 0.0:
        return False
    for c in range(n):
        p = c
        best = abs(w[c, c])
        for r in range(c + 1, n):
            if abs(w[r, c]) > best:
                best = abs(w[r, c])
                p = r
        if best <= 1e-10 * scale:
            return False
        if p != c:
            for k in range(c, n + D):
                tmp = w[c, k]
                w[c, k] = w[p, k]
                w[p, k] = tmp
        inv = 1.0 / w[c, c]
        for k in range(c, n + D):
            w[c, k] *= inv
        for r in range(n):
            f = w[r, c]
            if r != c and f != 0.0:
                for k in range(c, n + D):
                    w[r, k] -= f * w[c, k]
    # M^T Y = E_D: column b of Y is row b of M^-1
    for b in range(D):
        for k in range(n):
            out[b, k] = w[k, n + b]
    return True


#: Shepard sum sum_j V_j W_ij (self included) below which a particle keeps the first-order weights. On a
#: cubic-spline lattice (h = 1.3 dx) it is 1.00 inside, 0.76 on a face, 0.58 at a 2D corner or 3D edge and 0.45
#: at a 3D corner. Edges and corners have few neighbours on one side, and their quadratic weights are large:
#: in the linearised Gray plate (dx = 2 mm) they raise the highest frequency 4.7x above the first-order scheme's (2.4x
#: with them excluded), which the Courant step does not follow (benchmarks/validation/plate_modes_linear.py).
QUAD_MIN_SHEPARD = 2.0 / 3.0


@njit(cache=True)
def gradient_weights(M, D, ih3, kgc_i, kgq_i, quadratic, w, out):
    """Write the gradient weights of one particle from its moment matrix M (size D + D(D+1)/2).

    kgc_i[b, c] = (M^-1)[b, c] and kgq_i[b, m] = (M^-1)[b, D + m] / h^3 (the 1/h of the scaled gradient
    unknown times the 1/h^2 of the quadratic test functions).  Without ``quadratic``, or where M is singular,
    the particle takes the first-order weights of the gradient block (Bonet & Lok 1999), and where that is
    singular too, plain SPH (identity).  w (n, n + D) and out (D, n) are work arrays.
    """
    n = M.shape[0]
    if quadratic and _gradient_rows_of_inverse(M, n, D, w, out):
        for b in range(D):
            for c in range(D):
                kgc_i[b, c] = out[b, c]
            for m in range(n - D):
                kgq_i[b, m] = out[b, D + m] * ih3
        return
    for b in range(D):
        for m in range(n - D):
            kgq_i[b, m] = 0.0
    if _gradient_rows_of_inverse(M, D, D, w, out):
        for b in range(D):
            for c in range(D):
                kgc_i[b, c] = out[b, c]
        return
    for b in range(D):
        for c in range(D):
            kgc_i[b, c] = 1.0 if b == c else 0.0
