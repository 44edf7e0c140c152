"""Per-particle Grady-Kipp / Benz-Asphaug damage kernels, called from the generated SPH loop.

Per particle i and step (B&A95; miluphcuda ``src/internal_forces.cu``, ``src/damage.cu``):

1. sigma_max = largest principal value of the damaged stress sigma = -P_hat I + (1-D) S;
2. local strain eps = sigma_max / ((1-D) E), E = 9 K mu / (3 K + mu);
3. n_active = number of the particle's thresholds eps_j < eps; n_active_max = its running maximum;
4. d = D^(1/dim) grows at ``damage_rate`` (three variants, below) with c_g = ``crack_speed``;
5. d is capped at (n_active_max / n_flaws)^(1/dim), so D <= n_active_max / n_flaws.

The kernels never raise (``error_model="numpy"``, no ``raise``): inside a parallel loop on more than one thread,
Numba drops an exception raised on a worker thread and returns normally, leaving the rest of that thread's
particles unprocessed. A failure is a non-finite value instead, which the step's guard reports by particle.

Growth laws for dd/dt, R_s = kernel support radius in all three reference codes:
  0 ``benz_asphaug``: n_active c_g / R_s            (B&A95 "modified" law; miluphcuda)
  1 ``fraction``:     (n_active / n_flaws) c_g / R_s (Spheral GradyKippScalarDamage)
  2 ``cube_root``:    n_active^(1/3) c_g / R_s       (OpenSPH Damage.cpp)
"""

from __future__ import annotations

import math

from numba import njit

#: local strain of a fully damaged particle under tension: above every threshold, still finite
BROKEN_STRAIN = 1.0e300


@njit(cache=True, fastmath=False, error_model="numpy")
def youngs_modulus(bulk_modulus: float, shear_modulus: float) -> float:
    """E = 9 K mu / (3 K + mu) (isotropic elasticity; miluphcuda ``config_parameter.cu``)."""
    return 9.0 * bulk_modulus * shear_modulus / (3.0 * bulk_modulus + shear_modulus)


@njit(cache=True, fastmath=False, error_model="numpy")
def max_principal_stress_1d(sxx: float) -> float:
    """The only principal stress in 1-D."""
    return sxx


@njit(cache=True, fastmath=False, error_model="numpy")
def max_principal_stress_2d(sxx: float, sxy: float, syy: float, szz: float) -> float:
    """max(in-plane eigenvalue (sxx+syy)/2 + hypot((sxx-syy)/2, sxy), szz); szz = 0 for plane stress."""
    in_plane = 0.5 * (sxx + syy) + math.hypot(0.5 * (sxx - syy), sxy)
    return max(in_plane, szz)


@njit(cache=True, fastmath=False, error_model="numpy")
def max_principal_stress_3d(sxx: float, sxy: float, sxz: float, syy: float, syz: float, szz: float) -> float:
    """Largest eigenvalue of the symmetric 3x3 stress, closed form (Smith 1961 trigonometric method).

    With q = tr/3, B = A - qI, p = sqrt(|B|_F^2 / 6) and Bn = B/p, r = det(Bn)/2 = cos(3 phi), the
    eigenvalues are q + 2p cos(phi + 2 pi l/3), l = 0, 1, 2. The largest one, q + 2p cos(phi), is
    accurate for r >= 0. For r < 0 it loses half the digits as the two largest eigenvalues merge
    (r -> -1), so there the smallest eigenvalue of Bn, mu_3 = 2 cos(phi + 2 pi/3) (accurate, at least
    sqrt(3) below the others), is deflated: its eigenvector v is the longest cross product of two rows
    of Bn - mu_3 I, and the answer is q + p times the larger eigenvalue of Bn restricted to the plane
    normal to v (a 2x2 problem solved with hypot, no cancellation).

    The result is homogeneous of degree 1 in the stress, and so is every step: B is first scaled by the
    power of two 2^-e that brings its largest entry into [0.5, 1) (exact, no rounding), and the
    deflation works on Bn, whose entries are O(1) and whose longest row cross product has norm >= sqrt(3).
    Nothing underflows or overflows for any finite stress: unscaled, the cross products' squared norms
    go as |sigma|^4 and reach zero below |sigma| ~ 1e-81 Pa, values the stress takes at the leading
    edge of a wave's numerical precursor (docs/physics.md, section 9).
    """
    if sxy == 0.0 and sxz == 0.0 and syz == 0.0:
        return max(sxx, max(syy, szz))
    q = (sxx + syy + szz) / 3.0
    a = sxx - q
    b = syy - q
    c = szz - q
    big = max(max(abs(a), abs(b)), max(abs(c), max(abs(sxy), max(abs(sxz), abs(syz)))))
    e = math.frexp(big)[1]  # big = f 2^e, f in [0.5, 1): scaling by 2^-e is exact
    a = math.ldexp(a, -e)
    b = math.ldexp(b, -e)
    c = math.ldexp(c, -e)
    bxy = math.ldexp(sxy, -e)
    bxz = math.ldexp(sxz, -e)
    byz = math.ldexp(syz, -e)
    p = math.sqrt((a * a + b * b + c * c + 2.0 * (bxy * bxy + bxz * bxz + byz * byz)) / 6.0)  # >= 0.5/sqrt(6)
    scale = math.ldexp(p, e)  # p of the unscaled B
    a /= p
    b /= p
    c /= p
    bxy /= p
    bxz /= p
    byz /= p
    r = 0.5 * (a * (b * c - byz * byz) - bxy * (bxy * c - byz * bxz) + bxz * (bxy * byz - b * bxz))
    r = min(1.0, max(-1.0, r))
    phi = math.acos(r) / 3.0
    if r >= 0.0:
        return q + 2.0 * scale * math.cos(phi)
    smallest = 2.0 * math.cos(phi + 2.0 * math.pi / 3.0)  # of Bn, in [-2, -sqrt(3)]
    # eigenvector of the smallest eigenvalue: the longest cross product of two rows of Bn - smallest I
    m00 = a - smallest
    m11 = b - smallest
    m22 = c - smallest
    c01x, c01y, c01z = bxy * byz - bxz * m11, bxz * bxy - m00 * byz, m00 * m11 - bxy * bxy
    c02x, c02y, c02z = bxy * m22 - bxz * byz, bxz * bxz - m00 * m22, m00 * byz - bxy * bxz
    c12x, c12y, c12z = m11 * m22 - byz * byz, byz * bxz - bxy * m22, bxy * byz - m11 * bxz
    n01 = c01x * c01x + c01y * c01y + c01z * c01z
    n02 = c02x * c02x + c02y * c02y + c02z * c02z
    n12 = c12x * c12x + c12y * c12y + c12z * c12z
    if n01 >= n02 and n01 >= n12:
        vx, vy, vz, norm = c01x, c01y, c01z, math.sqrt(n01)
    elif n02 >= n12:
        vx, vy, vz, norm = c02x, c02y, c02z, math.sqrt(n02)
    else:
        vx, vy, vz, norm = c12x, c12y, c12z, math.sqrt(n12)
    vx /= norm
    vy /= norm
    vz /= norm
    # orthonormal basis (u, w) of the plane normal to v
    if abs(vx) <= abs(vy) and abs(vx) <= abs(vz):
        ux, uy, uz = 0.0, vz, -vy
    elif abs(vy) <= abs(vz):
        ux, uy, uz = -vz, 0.0, vx
    else:
        ux, uy, uz = vy, -vx, 0.0
    norm = math.sqrt(ux * ux + uy * uy + uz * uz)
    ux /= norm
    uy /= norm
    uz /= norm
    wx, wy, wz = vy * uz - vz * uy, vz * ux - vx * uz, vx * uy - vy * ux
    aux = a * ux + bxy * uy + bxz * uz
    auy = bxy * ux + b * uy + byz * uz
    auz = bxz * ux + byz * uy + c * uz
    awx = a * wx + bxy * wy + bxz * wz
    awy = bxy * wx + b * wy + byz * wz
    awz = bxz * wx + byz * wy + c * wz
    uu = ux * aux + uy * auy + uz * auz
    uw = wx * aux + wy * auy + wz * auz
    ww = wx * awx + wy * awy + wz * awz
    return q + scale * (0.5 * (uu + ww) + math.hypot(0.5 * (uu - ww), uw))


@njit(cache=True, fastmath=False, error_model="numpy")
def local_strain(sigma_max: float, damage: float, youngs_modulus: float) -> float:
    """eps = sigma_max / ((1-D) E) (B&A95; miluphcuda doc); 0 in compression, BROKEN_STRAIN at D >= 1."""
    if sigma_max <= 0.0:
        return 0.0
    if damage >= 1.0:
        return BROKEN_STRAIN
    return sigma_max / ((1.0 - damage) * youngs_modulus)


@njit(cache=True, fastmath=False, error_model="numpy")
def count_active(thresholds_row, n_flaws: int, strain: float) -> int:
    """Number of thresholds eps_j < strain among the first n_flaws (sorted) entries: binary search."""
    lo = 0
    hi = n_flaws
    while lo < hi:
        mid = (lo + hi) // 2
        if thresholds_row[mid] < strain:
            lo = mid + 1
        else:
            hi = mid
    return lo


@njit(cache=True, fastmath=False, error_model="numpy")
def damage_rate(n_active: int, n_flaws: int, crack_speed: float, support_radius: float, law: int) -> float:
    """d(D^(1/dim))/dt for ``law`` in grady_kipp.GROWTH_LAW (module docstring); 0 without active flaws."""
    if n_active <= 0:
        return 0.0
    growth = crack_speed / support_radius
    if law == 0:
        return n_active * growth
    if law == 1:
        return (n_active / n_flaws) * growth
    if law == 2:
        return n_active ** (1.0 / 3.0) * growth
    return math.nan  # unknown law (the schema admits none): a non-finite damage that guard() names


@njit(cache=True, fastmath=False, error_model="numpy")
def damage_cap(n_active_max: int, n_flaws: int, dim: int) -> float:
    """Cap on D^(1/dim): (n_active_max / n_flaws)^(1/dim) (miluphcuda ``damage.cu``); 0 without flaws."""
    if n_flaws <= 0:
        return 0.0
    return (min(n_active_max, n_flaws) / n_flaws) ** (1.0 / dim)


@njit(cache=True, fastmath=False, error_model="numpy")
def crack_speed(K: float, mu: float, damage: float, rho: float, factor: float) -> float:
    """c_g = factor * sqrt((K + 4 mu (1-D)/3) / rho): a fraction of the damaged longitudinal speed."""
    return factor * math.sqrt((K + 4.0 * mu * (1.0 - damage) / 3.0) / rho)


@njit(cache=True, fastmath=False, error_model="numpy")
def damaged_pressure(p: float, damage: float) -> float:
    """P_hat = (1-D) p for p < 0 (damaged material takes no tension), p otherwise (B&A95)."""
    if p < 0.0:
        return (1.0 - damage) * p
    return p


@njit(cache=True, fastmath=False, error_model="numpy")
def flaw_growth(smax, damage, K, mu, rho, thresholds_row, n_flaws, n_active, support_radius, law, crack_speed_factor):
    """Steps 2-4 of the module docstring for one particle: activate the flaws below eps = sigma_max / ((1-D) E)
    (the count only grows), then the rate of d = D^(1/dim). Returns (n_active, dd/dt)."""
    if smax > 0.0 and damage < 1.0:
        na = count_active(thresholds_row, n_flaws, local_strain(smax, damage, youngs_modulus(K, mu)))
        if na > n_active:
            n_active = na
    rate = 0.0
    if n_active > 0:
        rate = damage_rate(n_active, n_flaws, crack_speed(K, mu, damage, rho, crack_speed_factor), support_radius, law)
    return n_active, rate
