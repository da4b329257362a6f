"""The paper's tracker, eq. (2), (5)-(13), compiled: ``rls_pf`` one run at a time in numba.

The same algorithm as the numpy reference in :mod:`aptrack.trackers` (``engine="numpy"``), written
as one loop per run so that a step costs a few nanoseconds per particle instead of the numpy
path's ~150: numpy spends its time allocating and sweeping (runs, N) temporaries a dozen times per
step, which a fused loop over particles avoids. No library does this (filterpy's, Stone Soup's and
particles' filters are per-step numpy too), hence the hand-written kernel. Per step and run:

- eq. (5)-(6): the regressor row from the last six feed samples, divided by 8 h^3;
- eq. (9)-(10): the forgetting-factor RLS (or IV) update with the eigenvalue wind-up guard, and
  the bounded (a, b) (:class:`aptrack.identify.ForgettingRLS`, ``trackers._Identifier``);
- eq. (2): the zero-order-hold transition F(a), g(a) (:func:`aptrack.model.discretize`, the same
  series/closed-form split) and the held jerk noise, one normal draw per particle;
- eq. (11)-(12): the bootstrap weight update on linear weights, one vectorised exp per particle
  (the reference takes three, in logs); when that underflows (every particle beyond ~38 sigma)
  it is redone shifted by the largest likelihood, and in logs as the last resort, with the
  reference's recovery rule (every likelihood zero: uniform weights). For odd Student-t df the
  weight is a power of 1 / (1 + d^2 / df), with no exp at all;
- eq. (13): the predicted (before the update) and filtered (after) weighted means;
- resampling at ESS < threshold N (the four schemes of :mod:`aptrack.particle`) and the
  regularisation jitter of ``trackers._regularise``.

Random numbers: the kernel draws the numbers the reference draws from its ``numpy.random.Generator``
objects (SFC64 streams), in the same order, by running SFC64 and numpy's ziggurat inline on a copy
of each stream's state; so for the same seed both engines see identical random numbers and their
outputs agree to rounding (a test checks this). What differs is only the order of floating-point
sums and the fused multiply-adds.
"""

from __future__ import annotations

import math

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic
from numba.np.arrayobj import populate_array
from numba.np.random._constants import fi_double as _FI
from numba.np.random._constants import ki_double as _KI
from numba.np.random._constants import wi_double as _WI
from numba.np.random._constants import ziggurat_nor_inv_r as _ZIG_INV_R
from numba.np.random._constants import ziggurat_nor_r as _ZIG_R

from . import model

SCHEME_CODES = {"systematic": 0, "stratified": 1, "multinomial": 2, "residual": 3}
LIKELIHOOD_CODES = {"gaussian": 0, "student_t": 1}

#: Taylor coefficients of phi_1, phi_2, phi_3 (model's own), passed to the kernel as an argument
#: so that numba's on-disk cache can never hold stale constants.
PHI_COEFFICIENTS = np.stack([model._PHI_COEFFICIENTS[k] for k in (1, 2, 3)])
SERIES_THRESHOLD = model._SERIES_THRESHOLD

_BELOW_ONE = np.nextafter(1.0, 0.0)

# Below this total the unshifted linear weights have lost precision to underflow.
_TINY = 1e-280

# Floating-point licences of the hot loops. "contract" lets LLVM fuse a * b + c into one FMA;
# "reassoc" lets it reorder the particle sums so that they vectorise (the order is fixed for a
# given machine, so results are still reproducible bit for bit there). Neither "nnan" nor "ninf"
# in general: the kernel relies on -inf (dead weights, absent bounds) and NaN (missing samples);
# only the min reduction of _min_square_residual, which sees neither, has "nnan".
_SUMS = {"contract", "reassoc"}
_MAPS = {"contract"}


@intrinsic
def _int64_bits_as_float64(typingctx, bits):
    """Reinterpret an int64 bit pattern as a float64 (a no-op bitcast, which vectorises)."""
    sig = types.float64(types.int64)

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.DoubleType())

    return sig, codegen


@intrinsic
def _float64_bits_as_int64(typingctx, value):
    """Reinterpret a float64 as its int64 bit pattern."""
    sig = types.int64(types.float64)

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.IntType(64))

    return sig, codegen


@intrinsic
def _borrowed(typingctx, arrays):
    """The tuple's arrays without their reference counts (NULL meminfos), for the hot loops.

    Why: numba counts the references to every view it makes and every array it passes with an
    atomic increment and decrement (``lock inc``, several ns each): ~100 per run-step in
    :func:`run`, ~125 stepped, most of a run-step's fixed cost. Views of a borrowed array skip
    them. Only for arrays that outlive every use of the result: the function's own arguments,
    which its caller holds.
    """
    if not isinstance(arrays, types.BaseTuple) or not all(
        isinstance(t, types.Array) for t in arrays.types
    ):
        return None
    sig = arrays(arrays)

    def codegen(context, builder, signature, args):
        out = cgutils.get_null_value(context.get_value_type(signature.return_type))
        for i, ty in enumerate(signature.args[0].types):
            src = context.make_array(ty)(context, builder, builder.extract_value(args[0], i))
            dst = context.make_array(ty)(context, builder)
            populate_array(
                dst, data=src.data, shape=src.shape, strides=src.strides,
                itemsize=src.itemsize, meminfo=None,
            )
            out = builder.insert_value(out, dst._getvalue(), i)
        return out

    return sig, codegen


# 1.5 * 2^52: adding it rounds a double of magnitude < 2^51 to an integer, held in the low bits.
_ROUND_MAGIC = 6755399441055744.0
_LN2_HI = 0.6931471803691238  # ln 2 split so that k * _LN2_HI is exact for |k| < 2^20
_LN2_LO = 1.9082149292705877e-10


@njit(cache=True, fastmath=_MAPS, inline="always", error_model="numpy")
def _exp_nonpositive(v: float) -> float:
    """exp(v) for v <= 0, within 1 ulp of libm; 0 from -708 down (where exp < 3.3e-308).

    Why by hand: the weight update needs one exp per particle-step, and libm's scalar exp
    (about 5 ns here) would be half of the whole step; numba vectorises only this form (about
    1 ns). Cody-Waite reduction v = k ln 2 + r, |r| <= ln 2 / 2, a degree-13 Taylor polynomial
    for e^r (truncation below 2e-17), and 2^k built in the exponent bits. Exactness against
    libm is not needed (weights are relative), but it is tested to 2 ulp.
    """
    c = max(v, -708.0)
    shifted = c * 1.4426950408889634 + _ROUND_MAGIC
    k = shifted - _ROUND_MAGIC
    r = (c - k * _LN2_HI) - k * _LN2_LO
    p = 1.0 / 6227020800.0
    p = p * r + 1.0 / 479001600.0
    p = p * r + 1.0 / 39916800.0
    p = p * r + 1.0 / 3628800.0
    p = p * r + 1.0 / 362880.0
    p = p * r + 1.0 / 40320.0
    p = p * r + 1.0 / 5040.0
    p = p * r + 1.0 / 720.0
    p = p * r + 1.0 / 120.0
    p = p * r + 1.0 / 24.0
    p = p * r + 1.0 / 6.0
    p = p * r + 0.5
    p = p * r + 1.0
    p = p * r + 1.0
    # The low bits of `shifted` hold k; (k + 1023) << 52 is the double 2^k for k >= -1022.
    scale = _int64_bits_as_float64((_float64_bits_as_int64(shifted) + 1023) << 52)
    return p * scale if v > -708.0 else 0.0


@njit(cache=True, fastmath=_MAPS, error_model="numpy")
def exp_nonpositive(v: np.ndarray) -> np.ndarray:
    """Elementwise :func:`_exp_nonpositive` (for the tests)."""
    out = np.empty_like(v)
    for j in range(v.shape[0]):
        out[j] = _exp_nonpositive(v[j])
    return out


@njit(cache=True, fastmath=_SUMS, error_model="numpy")
def _propagate(
    x: np.ndarray, e: np.ndarray, scale: float, tr: np.ndarray, b: float, w: np.ndarray
) -> tuple[float, float]:
    """Eq. (2) for every particle, x = F x + g (b + scale e).

    Returns the sums of w x0 and w x0^2 (the predicted angle and its spread).
    """
    f01, f02, f12, f22 = tr[0], tr[1], tr[2], tr[3]
    g0, g1, g2 = tr[4], tr[5], tr[6]
    u0, u1, u2 = g0 * b, g1 * b, g2 * b
    x0, x1, x2 = x[0], x[1], x[2]
    acc = 0.0
    acc2 = 0.0
    for j in range(x0.shape[0]):
        ej = e[j] * scale
        a0 = x0[j] + f01 * x1[j] + f02 * x2[j] + u0 + g0 * ej
        x1[j] = x1[j] + f12 * x2[j] + u1 + g1 * ej
        x2[j] = f22 * x2[j] + u2 + g2 * ej
        x0[j] = a0
        acc += w[j] * a0
        acc2 += w[j] * (a0 * a0)
    return acc, acc2


@njit(cache=True, fastmath=_SUMS, error_model="numpy")
def _dot(w: np.ndarray, v: np.ndarray) -> tuple[float, float]:
    acc = 0.0
    acc2 = 0.0
    for j in range(w.shape[0]):
        acc += w[j] * v[j]
        acc2 += w[j] * (v[j] * v[j])
    return acc, acc2


@njit(cache=True, error_model="numpy")
def _log_likelihood(
    x0: np.ndarray, zk: float, sigma: float, kind: int, df: float, w: np.ndarray, ll: np.ndarray
) -> float:
    """trackers.log_likelihood into ll; returns its largest value over particles of weight > 0."""
    peak = -np.inf
    inv = 1.0 / sigma
    if kind == 0:
        for j in range(x0.shape[0]):
            d = (zk - x0[j]) * inv
            ll[j] = -0.5 * (d * d)
    else:
        for j in range(x0.shape[0]):
            d = (zk - x0[j]) * inv
            ll[j] = -0.5 * (df + 1.0) * math.log1p(d * d / df)
    for j in range(x0.shape[0]):
        if w[j] > 0.0 and ll[j] > peak:
            peak = ll[j]
    return peak


@njit(cache=True, fastmath=_MAPS, error_model="numpy")
def _reweight(out: np.ndarray, w: np.ndarray, c: float, ll: np.ndarray, peak: float) -> None:
    """Eq. (11): out = c w p(z|x) / p_max, the largest likelihood factor exactly 1."""
    for j in range(w.shape[0]):
        out[j] = (c * w[j]) * _exp_nonpositive(ll[j] - peak)


@njit(cache=True, fastmath=_MAPS, error_model="numpy")
def _reweight_student_odd(
    out: np.ndarray, w: np.ndarray, c: float, x0: np.ndarray, zk: float, sigma: float, df: float
) -> None:
    """Eq. (11) with the Student-t likelihood for odd df: out = c w (1 + d^2 / df)^(-(df+1)/2).

    For odd df the exponent (df + 1) / 2 is a whole number, so the factor is a power of
    1 / (1 + d^2 / df): a division and a few products, which vectorise, instead of a log1p and an
    exp per particle. Its largest value is 1 (at d = 0), and it underflows only beyond
    d ~ 1e77, where the caller's fallback takes over.
    """
    inv = 1.0 / sigma
    power = round(0.5 * (df + 1.0))
    inv_df = 1.0 / df
    for j in range(w.shape[0]):
        d = (zk - x0[j]) * inv
        q = 1.0 / (1.0 + (d * d) * inv_df)
        f = q
        for _ in range(power - 1):
            f = f * q
        out[j] = (c * w[j]) * f


@njit(cache=True, fastmath={"nnan", "nsz", "reassoc"}, error_model="numpy")
def _min_square_residual(x0: np.ndarray, w: np.ndarray, zk: float, inv: float) -> float:
    """The least ((z - x0) / sigma)^2 over particles of positive weight (inputs finite)."""
    best = np.inf
    for j in range(x0.shape[0]):
        d = (zk - x0[j]) * inv
        v = d * d if w[j] > 0.0 else np.inf
        best = min(best, v)
    return best


@njit(cache=True, fastmath=_MAPS, error_model="numpy")
def _reweight_gaussian_shifted(
    out: np.ndarray, w: np.ndarray, c: float, x0: np.ndarray, zk: float, sigma: float
) -> None:
    """The Gaussian update shifted by the largest likelihood among particles of positive weight.

    out = c w exp(-(d^2 - d_min^2) / 2), for when the unshifted form underflows.
    """
    inv = 1.0 / sigma
    d2min = _min_square_residual(x0, w, zk, inv)
    for j in range(w.shape[0]):
        d = (zk - x0[j]) * inv
        out[j] = (c * w[j]) * _exp_nonpositive(-0.5 * (d * d - d2min))


@njit(cache=True, fastmath=_MAPS, error_model="numpy")
def _reweight_gaussian(
    out: np.ndarray, w: np.ndarray, c: float, x0: np.ndarray, zk: float, sigma: float
) -> None:
    """Eq. (11) with the Gaussian likelihood in one pass: out = c w exp(-d^2 / 2), unshifted.

    Unlike the reference, the likelihood is not divided by its largest value first (that would
    be a second pass with a max that does not vectorise); the caller detects the rare case where
    this underflows (every particle beyond about 38 sigma) and redoes the update in logs. The
    factor c = 1 / sum(w) normalises the previous weights on the way.
    """
    inv = 1.0 / sigma
    for j in range(w.shape[0]):
        d = (zk - x0[j]) * inv
        out[j] = (c * w[j]) * _exp_nonpositive(-0.5 * (d * d))


@njit(cache=True, fastmath=_SUMS, error_model="numpy")
def _moments(x: np.ndarray, w: np.ndarray) -> tuple[float, float, float, float, float]:
    """Sums of w, w x (three components) and w^2 over particles."""
    x0, x1, x2 = x[0], x[1], x[2]
    t = 0.0
    s0 = 0.0
    s1 = 0.0
    s2 = 0.0
    sq = 0.0
    for j in range(w.shape[0]):
        wj = w[j]
        t += wj
        s0 += wj * x0[j]
        s1 += wj * x1[j]
        s2 += wj * x2[j]
        sq += wj * wj
    return t, s0, s1, s2, sq


@njit(cache=True, fastmath=_SUMS, error_model="numpy")
def _weighted_cov(x: np.ndarray, w: np.ndarray, m: np.ndarray, cov: np.ndarray) -> None:
    """particle.weighted_cov for normalised w about the mean m."""
    x0, x1, x2 = x[0], x[1], x[2]
    c00 = c01 = c02 = c11 = c12 = c22 = 0.0
    for j in range(w.shape[0]):
        d0 = x0[j] - m[0]
        d1 = x1[j] - m[1]
        d2 = x2[j] - m[2]
        wj = w[j]
        c00 += wj * d0 * d0
        c01 += wj * d0 * d1
        c02 += wj * d0 * d2
        c11 += wj * d1 * d1
        c12 += wj * d1 * d2
        c22 += wj * d2 * d2
    cov[0, 0] = c00
    cov[0, 1] = cov[1, 0] = c01
    cov[0, 2] = cov[2, 0] = c02
    cov[1, 1] = c11
    cov[1, 2] = cov[2, 1] = c12
    cov[2, 2] = c22


@njit(cache=True, fastmath=_MAPS, error_model="numpy")
def _gather_jitter(
    x: np.ndarray, xs: np.ndarray, idx: np.ndarray, e: np.ndarray, L: np.ndarray, c: float
) -> None:
    """The resampled copies x[idx], moved by the regularisation kernel c L e_j."""
    # L's entries and the rows in locals: LLVM cannot tell that the stores to xs leave L alone,
    # and would load L again for every particle.
    l00, l10, l11, l20, l21, l22 = L[0, 0], L[1, 0], L[1, 1], L[2, 0], L[2, 1], L[2, 2]
    x0, x1, x2 = x[0], x[1], x[2]
    y0, y1, y2 = xs[0], xs[1], xs[2]
    for j in range(idx.shape[0]):
        src = idx[j]
        e0 = c * e[3 * j]
        e1 = c * e[3 * j + 1]
        e2 = c * e[3 * j + 2]
        y0[j] = x0[src] + l00 * e0
        y1[j] = x1[src] + (l10 * e0 + l11 * e1)
        y2[j] = x2[src] + ((l20 * e0 + l21 * e1) + l22 * e2)


@njit(cache=True, error_model="numpy")
def _phi(k: int, z: float, coef: np.ndarray) -> float:
    """model._phi for one argument: the series below |z| = 2, the closed form above."""
    if abs(z) < SERIES_THRESHOLD:
        acc = 0.0
        row = coef[k - 1]
        for i in range(row.shape[0] - 1, -1, -1):
            acc = acc * z + row[i]
        return acc
    em1 = math.expm1(z)
    if k == 1:
        return em1 / z
    if k == 2:
        return (em1 - z) / z**2
    return (em1 - z - 0.5 * z**2) / z**3


@njit(cache=True, error_model="numpy")
def _transition(a: float, h: float, coef: np.ndarray, out: np.ndarray) -> None:
    """F(a) and g(a) of eq. (2) over one step: out = (F01, F02, F12, F22, g0, g1, g2)."""
    z = a * h
    p1 = _phi(1, z, coef)
    p2 = _phi(2, z, coef)
    out[0] = h
    out[1] = h**2 * p2
    out[2] = h * p1
    out[3] = math.exp(z)
    out[4] = h**3 * _phi(3, z, coef)
    out[5] = h**2 * p2
    out[6] = h * p1


@njit(cache=True, error_model="numpy")
def _discretize_series(z, ez, b, h, h2, h3, coef, F, u) -> bool:
    """model.discretize's F and u if every |z| is below the series threshold (else False).

    The same operations element by element (the Horner sums of model._horner, h^2 and h^3 and
    e^z from the caller's numpy), so the same numbers bit for bit.
    """
    for s in range(z.shape[0]):
        if not abs(z[s]) < SERIES_THRESHOLD:
            return False
    for s in range(z.shape[0]):
        p1 = _phi(1, z[s], coef)
        p2 = _phi(2, z[s], coef)
        p3 = _phi(3, z[s], coef)
        F[s, 0, 0] = 1.0
        F[s, 0, 1] = h
        F[s, 0, 2] = h2 * p2
        F[s, 1, 0] = 0.0
        F[s, 1, 1] = 1.0
        F[s, 1, 2] = h * p1
        F[s, 2, 0] = 0.0
        F[s, 2, 1] = 0.0
        F[s, 2, 2] = ez[s]
        u[s, 0] = (h3 * p3) * b[s]
        u[s, 1] = (h2 * p2) * b[s]
        u[s, 2] = (h * p1) * b[s]
    return True


def discretize(a: np.ndarray, b: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    """:func:`aptrack.model.discretize` for (S,) arrays a and b, bit for bit, mostly compiled.

    Why: the closed loop extrapolates every frame, and model's version makes ~100 small numpy
    calls (~100 us there, where the PF has just evicted numpy's working set). Compiled where
    every |a h| is below the series threshold (the bounded a always is at these frame rates);
    model's numpy otherwise.
    """
    z = a * h
    if z.ndim == 1 and b.shape == z.shape and b.dtype == np.float64:
        F = np.empty((z.shape[0], 3, 3))
        u = np.empty((z.shape[0], 3))
        if _discretize_series(z, np.exp(z), b, h, h**2, h**3, PHI_COEFFICIENTS, F, u):
            return F, u
    return model.discretize(a, b, h)


@njit(cache=True, error_model="numpy")
def _carry_series(z, ez, b, h, h2, h3, coef, mean, out) -> bool:
    """linear_extrapolate's F(a, h) m + u(a, b, h) if every |z| = |a h| is below the threshold.

    :func:`_discretize_series`'s F and u, then the product as numpy's einsum "sij,sj->si" forms
    it, ((F_i0 m_0 + F_i2 m_2) + F_i1 m_1) (its contiguous inner loop pairs the even and the odd
    terms; a test checks the bits), plus u. False (nothing written) where |z| is too large.
    """
    for s in range(z.shape[0]):
        if not abs(z[s]) < SERIES_THRESHOLD:
            return False
    F = np.empty((3, 3))
    u = np.empty(3)
    for s in range(z.shape[0]):
        p1 = _phi(1, z[s], coef)
        p2 = _phi(2, z[s], coef)
        p3 = _phi(3, z[s], coef)
        F[0, 0], F[0, 1], F[0, 2] = 1.0, h, h2 * p2
        F[1, 0], F[1, 1], F[1, 2] = 0.0, 1.0, h * p1
        F[2, 0], F[2, 1], F[2, 2] = 0.0, 0.0, ez[s]
        u[0] = (h3 * p3) * b[s]
        u[1] = (h2 * p2) * b[s]
        u[2] = (h * p1) * b[s]
        m0, m1, m2 = mean[s, 0], mean[s, 1], mean[s, 2]
        for i in range(3):
            out[s, i] = ((F[i, 0] * m0 + F[i, 2] * m2) + F[i, 1] * m1) + u[i]
    return True


def extrapolate(mean: np.ndarray, a: np.ndarray, b: np.ndarray, dt: float) -> np.ndarray:
    """``base.linear_extrapolate(mean, a, b, dt)`` for (S, 3) mean and (S,) a, b, bit for bit.

    Why: the closed loop extrapolates every frame, and the numpy form is a discretize and an
    einsum, a dozen small calls each slow after the kernel's sweep. Compiled where every
    |a dt| is below the series threshold (the bounded a always is at these frame rates), numpy's
    operations otherwise; e^(a dt) is numpy's, as in :func:`discretize`.
    """
    if math.isfinite(dt) and dt > 0 and mean.ndim == 2 and a.ndim == 1 and b.shape == a.shape:
        z = a * dt
        out = np.empty((z.shape[0], 3))
        if _carry_series(
            z, np.exp(z), b, dt, dt**2, dt**3, PHI_COEFFICIENTS, np.ascontiguousarray(mean), out
        ):
            return out
    from .trackers.base import linear_extrapolate

    return linear_extrapolate(mean, a, b, dt, discretize)


@njit(cache=True, error_model="numpy")
def bounded_params(
    theta: np.ndarray, P: np.ndarray, a_bounds: np.ndarray, b_bounds: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Every run's (a, b) in use, as ``rls_pf._bounded_params`` computes them.

    ``a_bounds`` and ``b_bounds``: (lo, hi), or empty for none (an inactive identification
    has none): a clipped to its bounds and b moved along the RLS covariance by P01 / P00 times
    the clip (added for every run, as numpy does, even where it is 0), then b clipped.
    """
    S = theta.shape[0]
    a = np.empty(S)
    b = np.empty(S)
    for s in range(S):
        ai = theta[s, 0]
        bi = theta[s, 1]
        if a_bounds.shape[0] == 2:
            clipped = min(max(ai, a_bounds[0]), a_bounds[1])
            bi = bi + P[s, 0, 1] / P[s, 0, 0] * (clipped - ai)
            ai = clipped
        if b_bounds.shape[0] == 2:
            bi = min(max(bi, b_bounds[0]), b_bounds[1])
        a[s] = ai
        b[s] = bi
    return a, b


@njit(cache=True, error_model="numpy")
def _row(window: np.ndarray, h: float, off: int) -> tuple[float, float, float]:
    """Eq. (5)-(6) from window[off:off + 6] (oldest first), as identify.regressor_row."""
    x_km4 = window[off]
    x_km3 = window[off + 1]
    x_km2 = window[off + 2]
    x_km1 = window[off + 3]
    x_kp1 = window[off + 5]
    phi = x_kp1 - 2.0 * x_km1 - 4.0 * x_km2 + 9.0 * x_km3 - 4.0 * x_km4
    lam1 = 8.0 * h * (x_km1 - 2.0 * x_km2 + x_km3)
    return phi, lam1, 8.0 * h**3


@njit(cache=True, error_model="numpy")
def _sym2_eigenvalues(p00: float, p01: float, p11: float) -> tuple[float, float]:
    """identify._sym2_eigenvalues, the same operations."""
    mid = 0.5 * (p00 + p11)
    half = 0.5 * (p00 - p11)
    rad = math.sqrt(half * half + p01 * p01)
    return mid + rad, mid - rad


@njit(cache=True, error_model="numpy")
def _rls_update(
    theta: np.ndarray, P: np.ndarray, phi: float, l1: float, l2: float, r: float, max_cov: float
) -> None:
    """ForgettingRLS.update for one run (eigenvalue guard; max_cov <= 0 means no guard)."""
    if not (math.isfinite(phi) and math.isfinite(l1) and math.isfinite(l2)):
        return
    pl0 = P[0, 0] * l1 + P[0, 1] * l2
    pl1 = P[1, 0] * l1 + P[1, 1] * l2
    den = r + (l1 * pl0 + l2 * pl1)
    g0 = pl0 / den
    g1 = pl1 / den
    innov = phi - (l1 * theta[0] + l2 * theta[1])
    t0 = theta[0] + g0 * innov
    t1 = theta[1] + g1 * innov
    q00 = (P[0, 0] - g0 * pl0) / r
    q01 = (P[0, 1] - g0 * pl1) / r
    q10 = (P[1, 0] - g1 * pl0) / r
    q11 = (P[1, 1] - g1 * pl1) / r
    q01 = 0.5 * (q01 + q10)
    if not (
        math.isfinite(t0)
        and math.isfinite(t1)
        and math.isfinite(q00)
        and math.isfinite(q01)
        and math.isfinite(q11)
    ):
        return
    if max_cov > 0.0:
        # identify.cap_eigenvalues, the same operations in the same order.
        top, low = _sym2_eigenvalues(q00, q01, q11)
        if top > max_cov:
            if low >= max_cov:
                q00, q01, q11 = max_cov, 0.0, max_cov
            else:
                va0, va1 = q01, top - q00
                vb0, vb1 = top - q11, q01
                na = va0 * va0 + va1 * va1
                nb = vb0 * vb0 + vb1 * vb1
                if na >= nb:
                    v0, v1, n2 = va0, va1, na
                else:
                    v0, v1, n2 = vb0, vb1, nb
                d = (top - max_cov) / n2
                q00, q01, q11 = q00 - d * v0 * v0, q01 - d * v0 * v1, q11 - d * v1 * v1
    theta[0] = t0
    theta[1] = t1
    P[0, 0] = q00
    P[0, 1] = q01
    P[1, 0] = q01
    P[1, 1] = q11


@njit(cache=True, error_model="numpy")
def _iv_update(
    theta: np.ndarray,
    P: np.ndarray,
    phi: float,
    l1: float,
    l2: float,
    z1: float,
    z2: float,
    r: float,
    max_cov: float,
) -> None:
    """ForgettingIV.update for one run: the instrument (z1, z2), P unsymmetric."""
    if not (
        math.isfinite(phi)
        and math.isfinite(l1)
        and math.isfinite(l2)
        and math.isfinite(z1)
        and math.isfinite(z2)
    ):
        return
    pz0 = P[0, 0] * z1 + P[0, 1] * z2
    pz1 = P[1, 0] * z1 + P[1, 1] * z2
    lp0 = l1 * P[0, 0] + l2 * P[1, 0]
    lp1 = l1 * P[0, 1] + l2 * P[1, 1]
    den = r + (l1 * pz0 + l2 * pz1)
    g0 = pz0 / den
    g1 = pz1 / den
    innov = phi - (l1 * theta[0] + l2 * theta[1])
    t0 = theta[0] + g0 * innov
    t1 = theta[1] + g1 * innov
    q00 = (P[0, 0] - g0 * lp0) / r
    q01 = (P[0, 1] - g0 * lp1) / r
    q10 = (P[1, 0] - g1 * lp0) / r
    q11 = (P[1, 1] - g1 * lp1) / r
    ok = True
    for v in (t0, t1, q00, q01, q10, q11):
        if not math.isfinite(v):
            ok = False
    if not ok:
        return
    if max_cov > 0.0:
        high, low = _sym2_eigenvalues(q00, 0.5 * (q01 + q10), q11)
        top = max(abs(high), abs(low))
        if top > max_cov:
            scale = max_cov / top
            q00 *= scale
            q01 *= scale
            q10 *= scale
            q11 *= scale
    theta[0] = t0
    theta[1] = t1
    P[0, 0] = q00
    P[0, 1] = q01
    P[1, 0] = q10
    P[1, 1] = q11


@njit(cache=True, error_model="numpy")
def _cholesky3(c: np.ndarray, L: np.ndarray) -> None:
    """Lower Cholesky factor of a 3 x 3 positive definite matrix."""
    for i in range(3):
        for j in range(i + 1):
            s = c[i, j]
            for k in range(j):
                s -= L[i, k] * L[j, k]
            if i == j:
                L[i, i] = math.sqrt(max(s, 0.0))
            else:
                L[i, j] = s / L[j, j] if L[j, j] > 0.0 else 0.0
        for j in range(i + 1, 3):
            L[i, j] = 0.0


@njit(cache=True, error_model="numpy")
def _search_right(cdf: np.ndarray, pos: float) -> int:
    """First j with pos < cdf[j] (np.searchsorted side="right")."""
    lo, hi = 0, cdf.shape[0]
    while lo < hi:
        mid = (lo + hi) // 2
        if pos < cdf[mid]:
            hi = mid
        else:
            lo = mid + 1
    return min(lo, cdf.shape[0] - 1)


@njit(cache=True, error_model="numpy")
def _cdf(w: np.ndarray, cdf: np.ndarray) -> None:
    """particle._cdf: cumulative weights divided by their total, the last entry exactly 1."""
    n = w.shape[0]
    acc = 0.0
    for j in range(n):
        acc += w[j]
        cdf[j] = acc
    for j in range(n):
        cdf[j] = cdf[j] / acc
    cdf[n - 1] = 1.0


@njit(cache=True, error_model="numpy")
def _resample(scheme: int, w: np.ndarray, u: np.ndarray, cdf: np.ndarray, idx: np.ndarray) -> None:
    """The schemes of aptrack.particle, for one run, given their uniforms u."""
    n = w.shape[0]
    if scheme == 3:  # residual: floor(N w) copies, multinomial on the normalised rest
        slot = 0
        for i in range(n):
            c = math.floor(n * w[i])
            for _ in range(c):
                idx[slot] = i
                slot += 1
        if slot < n:
            for i in range(n):
                s = n * w[i]
                cdf[i] = s - math.floor(s)
            acc = 0.0
            for i in range(n):
                acc += cdf[i]
                cdf[i] = acc
            for i in range(n):
                cdf[i] = cdf[i] / acc
            cdf[n - 1] = 1.0
            for t in range(n - slot):
                idx[slot + t] = _search_right(cdf, min(u[t], _BELOW_ONE))
        return
    if scheme == 2:  # multinomial: the uniforms in the order given
        _cdf(w, cdf)
        for j in range(n):
            idx[j] = _search_right(cdf, min(u[j], _BELOW_ONE))
        return
    # Systematic and stratified: sorted positions merged with the cumulative weights, summed on
    # the way (no cdf array). The last particle of positive weight takes whatever rounding
    # leaves above the sum, as the reference's cdf ending at exactly 1 does.
    last = n - 1
    while last > 0 and not w[last] > 0.0:
        last -= 1
    i = 0
    acc = w[0]
    for j in range(n):
        uj = u[0] if scheme == 0 else u[j]
        pos = min((uj + j) / n, _BELOW_ONE)
        while i < last and not pos < acc:
            i += 1
            acc += w[i]
        idx[j] = i


# The PF's random streams are numpy Generators on the SFC64 bit generator (trackers._streams).
# The kernel runs the same two algorithms inline on a copy of the 256-bit state: SFC64 itself
# (numpy's sfc64.h) and numpy's ziggurat for standard normals (random_standard_normal in
# numpy's distributions.c, as ported by numba, whose tables are used). Why not numba's own
# Generator support: it calls the bit generator through a function pointer and keeps the state
# in memory, 5 ns per normal here against 2.7 ns inline, and normals are half of a step's cost.
# A test checks that both give numpy's numbers bit for bit.


@njit(cache=True, inline="always", error_model="numpy")
def _sfc64(a: np.uint64, b: np.uint64, c: np.uint64, w: np.uint64):
    tmp = a + b + w
    w += np.uint64(1)
    a = b ^ (b >> np.uint64(11))
    b = c + (c << np.uint64(3))
    c = ((c << np.uint64(24)) | (c >> np.uint64(40))) + tmp
    return tmp, a, b, c, w


@njit(cache=True, inline="always", error_model="numpy")
def _sfc64_double(a: np.uint64, b: np.uint64, c: np.uint64, w: np.uint64):
    r, a, b, c, w = _sfc64(a, b, c, w)
    return np.float64(np.int64(r >> np.uint64(11))) * (1.0 / 9007199254740992.0), a, b, c, w


@njit(cache=True, inline="never", error_model="numpy")
def _ziggurat_rest(r: np.uint64, a: np.uint64, b: np.uint64, c: np.uint64, w: np.uint64):
    """Numpy's random_standard_normal from the point where the draw r left the fast path.

    Kept out of line (1% of draws), so that the fast path in `normals` stays a tight loop.
    """
    first = True
    while True:
        if not first:
            r, a, b, c, w = _sfc64(a, b, c, w)
        first = False
        idx = r & np.uint64(0xFF)
        r >>= np.uint64(8)
        sign = r & np.uint64(1)
        rabs = (r >> np.uint64(1)) & np.uint64(0x000FFFFFFFFFFFFF)
        x = np.float64(np.int64(rabs)) * _WI[idx]
        if sign:
            x = -x
        if rabs < _KI[idx]:
            return x, a, b, c, w
        if idx == 0:
            while True:
                u1, a, b, c, w = _sfc64_double(a, b, c, w)
                u2, a, b, c, w = _sfc64_double(a, b, c, w)
                xx = -_ZIG_INV_R * np.log1p(-u1)
                yy = -np.log1p(-u2)
                if yy + yy > xx * xx:
                    if (rabs >> np.uint64(8)) & np.uint64(1):
                        return -(_ZIG_R + xx), a, b, c, w
                    return _ZIG_R + xx, a, b, c, w
        else:
            u1, a, b, c, w = _sfc64_double(a, b, c, w)
            if (_FI[idx - 1] - _FI[idx]) * u1 + _FI[idx] < np.exp(-0.5 * x * x):
                return x, a, b, c, w


# The ziggurat's rectangle test in signed integers (the values are below 2^52).
_KI_SIGNED = _KI.astype(np.int64)


@njit(cache=True, error_model="numpy")
def normals(state: np.ndarray, out: np.ndarray, n: int) -> None:
    """out[:n] = Generator(SFC64).standard_normal(n) for the SFC64 state (advanced in place)."""
    a, b, c, w = state[0], state[1], state[2], state[3]
    for j in range(n):
        r, a, b, c, w = _sfc64(a, b, c, w)
        # The ziggurat's fast path: 8 bits pick the rectangle, 1 the sign, 52 the abscissa.
        idx = np.int64(r & np.uint64(0xFF))
        rabs = np.int64((r >> np.uint64(9)) & np.uint64(0x000FFFFFFFFFFFFF))
        x = np.float64(rabs) * _WI[idx]
        if (r >> np.uint64(8)) & np.uint64(1):
            x = -x
        if rabs < _KI_SIGNED[idx]:
            out[j] = x
        else:
            out[j], a, b, c, w = _ziggurat_rest(r, a, b, c, w)
    state[0], state[1], state[2], state[3] = a, b, c, w


@njit(cache=True, error_model="numpy")
def uniforms(state: np.ndarray, out: np.ndarray, n: int) -> None:
    """out[:n] = Generator(SFC64).random(n) for the SFC64 state (advanced in place)."""
    a, b, c, w = state[0], state[1], state[2], state[3]
    for j in range(n):
        out[j], a, b, c, w = _sfc64_double(a, b, c, w)
    state[0], state[1], state[2], state[3] = a, b, c, w


def sfc64_state(gen: np.random.Generator) -> np.ndarray:
    """A copy of an SFC64 Generator's 256-bit state, for the kernel."""
    state = gen.bit_generator.state
    if state["bit_generator"] != "SFC64":
        raise TypeError(f"the kernel runs SFC64 streams, got {state['bit_generator']}")
    return np.array(state["state"]["state"], dtype=np.uint64)


# The kernel's options, passed as two arrays so that every entry point takes the same few
# arguments (indices into ``fp``, float options, and ``ip``, integer flags).
F_NOISE_SCALE, F_SIGMA, F_DF, F_THRESHOLD, F_REG, F_FORGET, F_MAXCOV, F_GATE = range(8)
F_A_LO, F_A_HI, F_B_LO, F_B_HI, F_H = range(8, 13)
F_INNOV_GATE, F_RESCUE_ESS, F_ACCEL_STD = range(13, 16)
N_FP = 16
I_LIKELIHOOD, I_SCHEME, I_ACTIVE, I_IV, I_FEED_FILTERED, I_REACQUIRE, I_FILL = range(7)
N_IP = 7
# Per-run scalars of the filter's state (``st``): the weights' sum, the last prediction and its
# predictive variance (for the identification's gate), the a whose transition ``tr`` holds, and
# the (a, b) the last prediction used; for the innovation gate, the consecutive measurements it
# has rejected, the last finite measurement and its age in frames.
S_WSUM, S_PRED, S_SPREAD, S_A_PREV, S_USED_A, S_USED_B = range(6)
S_MISSES, S_ZPREV, S_ZAGE, S_FEED_GAP = range(6, 10)
N_ST = 10
#: identification.FILL_MAX: the longest gap in the feed filled with the prediction.
FILL_MAX = 5
#: Per-run counters (``counts``): resampling events, underflow fallbacks, collapse rescues and
#: re-initialisations.
C_RESAMPLES, C_FALLBACKS, C_RESCUES, C_REINITS = range(4)
N_COUNTS = 4


def options(opts: dict, h: float, max_cov: float | None) -> tuple[np.ndarray, np.ndarray]:
    """The kernel's (fp, ip) option arrays from a tracker's resolved options."""
    q = opts["process_noise"] if opts["pf_process_noise"] is None else opts["pf_process_noise"]
    a_lo, a_hi = opts["a_bounds"] if opts["a_bounds"] is not None else (-np.inf, np.inf)
    b_lo, b_hi = opts["b_bounds"] if opts["b_bounds"] is not None else (-np.inf, np.inf)
    fp = np.empty(N_FP)
    fp[F_NOISE_SCALE] = np.sqrt(q / h)
    fp[F_SIGMA] = opts["meas_std"]
    fp[F_DF] = opts["likelihood_df"]
    fp[F_THRESHOLD] = opts["resample_threshold"]
    fp[F_REG] = opts["regularisation"]
    fp[F_FORGET] = opts["forgetting"]
    fp[F_MAXCOV] = -1.0 if max_cov is None else max_cov  # -1: no guard
    fp[F_GATE] = np.inf if opts["identify_gate"] is None else opts["identify_gate"]
    fp[F_A_LO], fp[F_A_HI], fp[F_B_LO], fp[F_B_HI] = a_lo, a_hi, b_lo, b_hi
    fp[F_H] = h
    fp[F_INNOV_GATE] = np.inf if opts["innovation_gate"] is None else opts["innovation_gate"]
    fp[F_RESCUE_ESS] = 0.0 if opts["rescue_ess"] is None else opts["rescue_ess"]
    fp[F_ACCEL_STD] = opts["prior_std"][2]
    ip = np.zeros(N_IP, dtype=np.int64)
    ip[I_REACQUIRE] = 0 if opts["reacquire_after"] is None else opts["reacquire_after"]
    ip[I_FILL] = opts["identify_fill"] == "prediction"
    ip[I_LIKELIHOOD] = LIKELIHOOD_CODES[opts["likelihood"]]
    ip[I_SCHEME] = SCHEME_CODES[opts["resampling"]]
    ip[I_IV] = opts["estimator"] == "iv"
    ip[I_FEED_FILTERED] = opts["identify_from"] == "filtered"
    return fp, ip


@njit(cache=True, error_model="numpy")
def _bounded(theta: np.ndarray, P: np.ndarray, active: bool, fp: np.ndarray) -> tuple[float, float]:
    """The (a, b) in use, bounded as trackers' _Identifier.params."""
    a = theta[0]
    b = theta[1]
    if active:
        a_lo, a_hi = fp[F_A_LO], fp[F_A_HI]
        if a < a_lo or a > a_hi:
            clipped = min(max(a, a_lo), a_hi)
            b = b + P[0, 1] / P[0, 0] * (clipped - a)
            a = clipped
        b = min(max(b, fp[F_B_LO]), fp[F_B_HI])
    return a, b


@njit(cache=True, error_model="numpy")
def _predict_one(
    first: bool,
    xa: np.ndarray,
    w: np.ndarray,
    st: np.ndarray,
    theta: np.ndarray,
    P: np.ndarray,
    tr: np.ndarray,
    noise_state: np.ndarray,
    e: np.ndarray,
    fp: np.ndarray,
    ip: np.ndarray,
    coef: np.ndarray,
) -> float:
    """One run's prediction into the next frame (the hand-over frame when ``first``).

    Eq. (2) on every particle with the bounded (a, b); returns the predicted angle (eq. 13
    before the update). The hand-over frame moves nothing but draws its (unused) noise row,
    as every frame does, so that a run's stream does not depend on where it was handed over.
    """
    N = xa.shape[1]
    sigma = fp[F_SIGMA]
    a, b = _bounded(theta, P, ip[I_ACTIVE] != 0, fp)
    st[S_USED_A] = a
    st[S_USED_B] = b
    if a != st[S_A_PREV]:
        _transition(a, fp[F_H], coef, tr)
        st[S_A_PREV] = a
    normals(noise_state, e, N)
    if first:
        acc, acc2 = _dot(w, xa[0])
    else:
        acc, acc2 = _propagate(xa, e, fp[F_NOISE_SCALE], tr, b, w)
    wsum = st[S_WSUM]
    pred = acc / wsum
    st[S_PRED] = pred
    # Predictive variance of the measurement, for the identification's validation gate.
    st[S_SPREAD] = max(acc2 / wsum - pred * pred, 0.0) + sigma * sigma
    return pred


@njit(cache=True, error_model="numpy")
def _gaussian_rescue(
    xa: np.ndarray,
    w: np.ndarray,
    zk: float,
    sigma: float,
    m: np.ndarray,
    cov: np.ndarray,
    L: np.ndarray,
    e: np.ndarray,
    jitter_state: np.ndarray,
) -> None:
    """The cloud redrawn from the Kalman update of its predictive mean and covariance.

    m_p, P_p: the weighted moments of the predicted cloud (weights ``w``, unnormalised);
    K = P_p H^T / (H P_p H^T + sigma^2), H = (1, 0, 0); m = m_p + K (z - m_p0),
    P = P_p - K K^T (P_p00 + sigma^2); particles m + L e, L L^T = P, from the jitter stream.
    """
    N = w.shape[0]
    t, s0, s1, s2, _ = _moments(xa, w)
    m[0] = s0 / t
    m[1] = s1 / t
    m[2] = s2 / t
    wn = np.empty(N)
    for j in range(N):
        wn[j] = w[j] / t
    _weighted_cov(xa, wn, m, cov)
    S = cov[0, 0] + sigma * sigma
    k0, k1, k2 = cov[0, 0] / S, cov[1, 0] / S, cov[2, 0] / S
    innov = zk - m[0]
    m[0] += k0 * innov
    m[1] += k1 * innov
    m[2] += k2 * innov
    k = (k0, k1, k2)
    for i in range(3):
        for j in range(3):
            cov[i, j] -= k[i] * k[j] * S
    floor = 1e-30 + 1e-12 * (cov[0, 0] + cov[1, 1] + cov[2, 2])
    for i in range(3):
        cov[i, i] += floor
    _cholesky3(cov, L)
    normals(jitter_state, e, 3 * N)
    x0, x1, x2 = xa[0], xa[1], xa[2]
    for j in range(N):
        e0, e1, e2 = e[3 * j], e[3 * j + 1], e[3 * j + 2]
        x0[j] = m[0] + L[0, 0] * e0
        x1[j] = m[1] + (L[1, 0] * e0 + L[1, 1] * e1)
        x2[j] = m[2] + ((L[2, 0] * e0 + L[2, 1] * e1) + L[2, 2] * e2)


@njit(cache=True, error_model="numpy")
def _update_one(
    zk: float,
    X: np.ndarray,
    cur: int,
    W: np.ndarray,
    wc: int,
    spare: np.ndarray,
    st: np.ndarray,
    m: np.ndarray,
    theta: np.ndarray,
    P: np.ndarray,
    window: np.ndarray,
    uniform_state: np.ndarray,
    jitter_state: np.ndarray,
    counts: np.ndarray,
    ll: np.ndarray,
    e: np.ndarray,
    cdf: np.ndarray,
    idx: np.ndarray,
    u: np.ndarray,
    cov: np.ndarray,
    L: np.ndarray,
    fp: np.ndarray,
    ip: np.ndarray,
) -> tuple[int, int]:
    """One run's measurement update, resampling and identification feed.

    ``X`` (B, 3, N) and ``W`` (B', N) are pools of particle sets and weight vectors: the run's
    are ``X[cur]`` and ``W[wc]`` (returned, updated), and ``spare`` = (x, w) indexes the free
    ones, which take the resampled cloud and the updated weights; the ones they replace become
    the spare. The posterior mean goes to ``m``; ``counts`` holds the run's resampling events
    and underflow fallbacks.
    """
    N = X.shape[2]
    xa = X[cur]
    w = W[wc]
    w_new = W[spare[1]]
    sigma = fp[F_SIGMA]
    likelihood = ip[I_LIKELIHOOD]
    df = fp[F_DF]
    student_odd = likelihood == 1 and df == math.floor(df) and int(df) % 2 == 1 and df < 100
    wsum = st[S_WSUM]
    h = fp[F_H]
    finite = math.isfinite(zk)
    # The innovation gate: a measurement this far out of the predictive distribution is not
    # the target (an outlier), or the filter has lost it; the filter coasts. After
    # ``reacquire_after`` such measurements in a row it is the filter that is wrong, and the
    # cloud is drawn anew about the measurements (two-point initiation).
    gated = finite and abs(zk - st[S_PRED]) > fp[F_INNOV_GATE] * math.sqrt(st[S_SPREAD])
    reinit = False
    if gated:
        st[S_MISSES] += 1.0
        reinit = ip[I_REACQUIRE] > 0 and st[S_MISSES] >= ip[I_REACQUIRE]
    elif finite:
        st[S_MISSES] = 0.0
    if reinit:
        counts[C_REINITS] += 1
        st[S_MISSES] = 0.0
        if math.isfinite(st[S_ZPREV]):
            rate = (zk - st[S_ZPREV]) / (st[S_ZAGE] * h)
            rate_std = math.sqrt(2.0) * sigma / (st[S_ZAGE] * h)
        else:
            rate = 0.0
            rate_std = 0.0
        normals(jitter_state, e, 3 * N)
        x0, x1, x2 = xa[0], xa[1], xa[2]
        for j in range(N):
            x0[j] = zk + sigma * e[3 * j]
            x1[j] = rate + rate_std * e[3 * j + 1]
            x2[j] = fp[F_ACCEL_STD] * e[3 * j + 2]
            w[j] = 1.0 / N
        total, s0, s1, s2, sq = _moments(xa, w)
    elif finite and not gated:
        if likelihood == 0:
            _reweight_gaussian(w_new, w, 1.0 / wsum, xa[0], zk, sigma)
        elif student_odd:
            _reweight_student_odd(w_new, w, 1.0 / wsum, xa[0], zk, sigma, df)
        else:
            peak = _log_likelihood(xa[0], zk, sigma, likelihood, df, w, ll)
            if peak > -np.inf:
                _reweight(w_new, w, 1.0 / wsum, ll, peak)
            else:
                w_new[:] = 0.0  # the fallback below applies the recovery rule
        total, s0, s1, s2, sq = _moments(xa, w_new)
        if likelihood == 0 and not (total > _TINY and math.isfinite(total)):
            # Every particle beyond ~38 sigma (a lost track, an outlier): shift by the
            # largest likelihood, still vectorised.
            counts[C_FALLBACKS] += 1
            _reweight_gaussian_shifted(w_new, w, 1.0 / wsum, xa[0], zk, sigma)
            total, s0, s1, s2, sq = _moments(xa, w_new)
        if not (total > _TINY and math.isfinite(total)):
            # The linear weights underflowed (or came close) where log-weights would not:
            # redo this update in logs, as particle.log_likelihood_update does, with its
            # recovery rule (every likelihood zero: uniform weights).
            counts[C_FALLBACKS] += likelihood != 0  # a Gaussian update was counted above
            _log_likelihood(xa[0], zk, sigma, likelihood, df, w, ll)
            top = -np.inf
            for j in range(N):
                ll[j] = math.log(w[j]) + ll[j] if w[j] > 0.0 else -np.inf
                top = max(top, ll[j])
            for j in range(N):
                w_new[j] = math.exp(ll[j] - top) if top > -np.inf else 1.0 / N
            total, s0, s1, s2, sq = _moments(xa, w_new)
        if total * (total / sq) < fp[F_RESCUE_ESS] * N:
            # The cloud collapsed onto a few particles: the measurement lies in its tail (after
            # a long gap, a fast maneuver or a wrong model) and the particle approximation of
            # the update has failed. Rescue: the Gaussian (Kalman) update of the predictive
            # moments, and a cloud drawn anew from it.
            counts[C_RESCUES] += 1
            _gaussian_rescue(xa, w, zk, sigma, m, cov, L, e, jitter_state)
            for j in range(N):
                w_new[j] = 1.0 / N
            total, s0, s1, s2, sq = _moments(xa, w_new)
        wc, spare[1] = spare[1], wc
        w = W[wc]
    else:
        total, s0, s1, s2, sq = _moments(xa, w)
    if finite:
        st[S_ZPREV] = zk
        st[S_ZAGE] = 1.0
    else:
        st[S_ZAGE] += 1.0
    st[S_WSUM] = total
    inv = 1.0 / total
    m[0] = s0 * inv
    m[1] = s1 * inv
    m[2] = s2 * inv
    # ESS = 1 / sum (w / total)^2.
    threshold = fp[F_THRESHOLD]
    if threshold >= 1.0 or total * (total / sq) < threshold * N:
        counts[C_RESAMPLES] += 1
        for j in range(N):
            w[j] = w[j] * inv  # the schemes take normalised weights
        c = 0.0
        regularisation = fp[F_REG]
        if regularisation > 0.0:
            _weighted_cov(xa, w, m, cov)
            floor = 1e-30 + 1e-12 * (cov[0, 0] + cov[1, 1] + cov[2, 2])
            for p in range(3):
                cov[p, p] += floor
            _cholesky3(cov, L)
            h_opt = (4.0 / (N * 5.0)) ** (1.0 / 7.0)
            c = regularisation * h_opt
        scheme = ip[I_SCHEME]
        uniforms(uniform_state, u, 1 if scheme == 0 else N)
        _resample(scheme, w, u, cdf, idx)
        if regularisation > 0.0:
            normals(jitter_state, e, 3 * N)
        else:
            e[:] = 0.0
        _gather_jitter(xa, X[spare[0]], idx, e, L, c)
        cur, spare[0] = spare[0], cur
        w[:] = 1.0 / N
        st[S_WSUM] = 1.0
    if ip[I_ACTIVE] != 0:
        if ip[I_FEED_FILTERED] != 0:
            fed = m[0]
        elif abs(zk - st[S_PRED]) <= fp[F_GATE] * math.sqrt(st[S_SPREAD]):
            fed = zk
        else:
            fed = np.nan
        if ip[I_FILL] != 0 and ip[I_FEED_FILTERED] == 0:
            # A short gap is filled with the prediction, which keeps the rows going.
            if math.isnan(fed):
                st[S_FEED_GAP] += 1.0
                if st[S_FEED_GAP] <= FILL_MAX:
                    fed = st[S_PRED]
            else:
                st[S_FEED_GAP] = 0.0
        for i in range(11):
            window[i] = window[i + 1]
        window[11] = fed
        scale = 1.0 / (8.0 * h**3)
        forgetting, max_cov = fp[F_FORGET], fp[F_MAXCOV]
        phi, l1, l2 = _row(window, h, 6)
        if ip[I_IV] != 0:
            _, y1, y2 = _row(window, h, 0)
            _iv_update(
                theta, P, phi * scale, l1 * scale, l2 * scale, y1 * scale, y2 * scale,
                forgetting, max_cov,
            )
        else:
            _rls_update(theta, P, phi * scale, l1 * scale, l2 * scale, forgetting, max_cov)
    return cur, wc


class State:
    """The compiled PF's state over S runs, as arrays the kernels update in place.

    ``X`` (S + 1, 3, N) particles (structure of arrays, so that the particle loops vectorise)
    and ``W`` (S + 1, N) unnormalised weights: pools where run s's are ``X[cur[s]]`` and
    ``W[wc[s]]`` and one of each is spare (``spare``, for :func:`_update_one`). One spare shared
    by the runs instead of a pair per run: it is the set the previous run just gave up, still in
    the cache, so that a run's update touches 32 KB of its own instead of 40 to 64 (and L2
    holds more of the 100 runs' state between the frame's two passes). Weights are kept with
    their sum (``st``), so that the normalisation is folded into the next update's product
    instead of costing a pass of its own. ``theta``,
    ``P``, ``window``: each run's identification; ``rng`` (S, 3, 4): the SFC64 states of its
    process-noise, resampling and jitter streams; ``counts`` (S, 2): resampling events and
    underflow fallbacks. The work arrays are shared by the runs (one run is stepped at a time).
    """

    def __init__(self, S: int, N: int, theta0: np.ndarray, p0: np.ndarray, rng: np.ndarray):
        self.X = np.zeros((S + 1, 3, N))
        self.W = np.full((S + 1, N), 1.0 / N)
        self.cur = np.arange(S)
        self.wc = np.arange(S)
        self.spare = np.array([S, S])
        self.st = np.zeros((S, N_ST))
        self.st[:, S_WSUM] = 1.0
        self.st[:, S_A_PREV] = np.nan
        self.st[:, S_ZPREV] = np.nan
        self.m = np.full((S, 3), np.nan)
        self.theta = np.array(np.broadcast_to(theta0, (S, 2)), dtype=float)
        self.P = np.array(np.broadcast_to(p0, (S, 2, 2)), dtype=float)
        self.window = np.full((S, 12), np.nan)
        self.tr = np.empty((S, 7))
        self.rng = rng
        self.counts = np.zeros((S, N_COUNTS), dtype=np.int64)
        self.ll = np.empty(N)
        self.e = np.empty(3 * N)
        self.cdf = np.empty(N)
        self.idx = np.empty(N, dtype=np.int64)
        self.u = np.empty(N)
        self.cov = np.empty((3, 3))
        self.L = np.zeros((3, 3))
        self.backward = True  # the direction of the last fused sweep (update_predict)

    def predict(self, runs, first, fp, ip, coef, out, used):
        """Eq. (2) into the next frame for the runs flagged in ``runs``.

        Their predicted angles go to ``out`` and the (a, b) they used to ``used``; the other
        runs' ``out`` is NaN (no estimate) and their ``used`` is left as it is.
        """
        step_predict(
            runs, first, self.X, self.cur, self.W, self.wc, self.st, self.theta, self.P,
            self.tr, self.rng, self.e, fp, ip, coef, out, used,
        )

    def update_predict(self, runs, z, fp, ip, coef, out, used):
        """:meth:`update` then :meth:`predict` (not a hand-over frame), run by run.

        The runs are visited first to last and last to first in turn (see
        :func:`step_update_predict`).
        """
        self.backward = not self.backward
        step_update_predict(
            runs, z, self.X, self.cur, self.W, self.wc, self.spare, self.st, self.m, self.theta,
            self.P, self.tr, self.window, self.rng, self.counts, self.ll, self.e, self.cdf,
            self.idx, self.u, self.cov, self.L, fp, ip, coef, out, used, self.backward,
        )

    def update(self, runs, z, fp, ip):
        """The measurement update of the runs flagged in ``runs`` (z NaN: coast)."""
        step_update(
            runs, z, self.X, self.cur, self.W, self.wc, self.spare, self.st, self.m, self.theta,
            self.P,
            self.window, self.rng, self.counts, self.ll, self.e, self.cdf, self.idx, self.u,
            self.cov, self.L, fp, ip,
        )


@njit(cache=True, error_model="numpy")
def step_predict(runs, first, X, cur, W, wc, st, theta, P, tr, rng, e, fp, ip, coef, out, used):
    """One frame's prediction of every flagged run (:func:`_predict_one`)."""
    X, W, st, theta, P, tr, rng, e, fp, ip, coef, out, used = _borrowed(
        (X, W, st, theta, P, tr, rng, e, fp, ip, coef, out, used)
    )
    for s in range(st.shape[0]):
        if runs[s]:
            out[s] = _predict_one(
                first[s], X[cur[s]], W[wc[s]], st[s], theta[s], P[s], tr[s], rng[s, 0],
                e, fp, ip, coef,
            )
            used[s, 0] = st[s, S_USED_A]
            used[s, 1] = st[s, S_USED_B]
        else:
            out[s] = np.nan


@njit(cache=True, error_model="numpy")
def step_update(
    runs, z, X, cur, W, wc, spare, st, m, theta, P, window, rng, counts, ll, e, cdf, idx, u,
    cov, L, fp, ip,
):
    """One frame's update of every flagged run (:func:`_update_one`)."""
    X, W, spare, st, m, theta, P, window, rng, counts = _borrowed(
        (X, W, spare, st, m, theta, P, window, rng, counts)
    )
    ll, e, cdf, idx, u, cov, L, fp, ip = _borrowed((ll, e, cdf, idx, u, cov, L, fp, ip))
    # Last run first: the runs the prediction visited last are still in the cache (the 2 MB L2
    # holds about 60 of 100 runs' 32 KB). The runs are independent, so the order is free.
    S = st.shape[0]
    for i in range(S):
        s = S - 1 - i
        if runs[s]:
            cur[s], wc[s] = _update_one(
                z[s], X, cur[s], W, wc[s], spare, st[s], m[s], theta[s], P[s], window[s],
                rng[s, 1], rng[s, 2], counts[s], ll, e, cdf, idx, u, cov, L, fp, ip,
            )


@njit(cache=True, error_model="numpy")
def step_update_predict(
    runs, z, X, cur, W, wc, spare, st, m, theta, P, tr, window, rng, counts, ll, e, cdf, idx, u,
    cov, L, fp, ip, coef, out, used, backward,
):
    """:func:`step_update` then :func:`step_predict` (not a hand-over frame), run by run.

    Why: the prediction then finds the run's particles in L1 from its update, as in
    :func:`run`, instead of fetching 100 runs' state from L3 a second time (the closed loop
    steps in this order). ``backward``: visit the runs last to first, which the caller
    alternates from frame to frame: 100 runs' 32 KB each overflow the 2 MB L2, and a sweep in
    the same direction every frame finds none of them there (the cache holds the sweep's end,
    which the next sweep reaches last), one in the other direction starts on the runs the last
    one left in the cache. The runs are independent, so the order changes no number.
    """
    X, W, spare, st, m, theta, P, tr, window, rng, counts = _borrowed(
        (X, W, spare, st, m, theta, P, tr, window, rng, counts)
    )
    ll, e, cdf, idx, u, cov, L = _borrowed((ll, e, cdf, idx, u, cov, L))
    fp, ip, coef, out, used = _borrowed((fp, ip, coef, out, used))
    S = st.shape[0]
    for i in range(S):
        s = S - 1 - i if backward else i
        if runs[s]:
            cur[s], wc[s] = _update_one(
                z[s], X, cur[s], W, wc[s], spare, st[s], m[s], theta[s], P[s], window[s],
                rng[s, 1], rng[s, 2], counts[s], ll, e, cdf, idx, u, cov, L, fp, ip,
            )
            out[s] = _predict_one(
                False, X[cur[s]], W[wc[s]], st[s], theta[s], P[s], tr[s], rng[s, 0], e, fp, ip,
                coef,
            )
            used[s, 0] = st[s, S_USED_A]
            used[s, 1] = st[s, S_USED_B]
        else:
            out[s] = np.nan


@njit(cache=True, error_model="numpy")
def run(
    z: np.ndarray,
    x: np.ndarray,
    rng: np.ndarray,
    theta0: np.ndarray,
    p0: np.ndarray,
    fp: np.ndarray,
    ip: np.ndarray,
    coef: np.ndarray,
    predicted: np.ndarray,
    filtered: np.ndarray,
    used: np.ndarray,
) -> np.ndarray:
    """One run of ``rls_pf`` over a whole series: the per-frame steps in one compiled loop.

    Fills predicted (T,), filtered (T, 3) and used (T, 2); returns the run's counters (the
    ``C_*`` indices: resampling events, weight updates redone because the plain linear update
    underflowed, collapse rescues, re-initialisations). ``x``
    (N, 3) holds the prior particles' offsets from the hand-over mean (0, 0, 0), which is
    added at the run's first finite measurement; ``rng`` (3, 4) the SFC64 states of the run's
    process-noise, resampling and jitter streams, advanced in place. Before the hand-over the
    run has no estimate (NaN) and draws nothing. Work arrays are allocated once per run;
    nothing grows with T.
    """
    N = x.shape[0]
    X = np.empty((2, 3, N))
    W = np.full((2, N), 1.0 / N)
    st = np.zeros(N_ST)
    st[S_WSUM] = 1.0
    st[S_A_PREV] = np.nan
    st[S_ZPREV] = np.nan
    m = np.empty(3)
    tr = np.empty(7)
    theta = theta0.copy()
    P = p0.copy()
    window = np.full(12, np.nan)
    counts = np.zeros(N_COUNTS, dtype=np.int64)
    ll = np.empty(N)
    e = np.empty(3 * N)
    cdf = np.empty(N)
    idx = np.empty(N, dtype=np.int64)
    u = np.empty(N)
    cov = np.empty((3, 3))
    L = np.zeros((3, 3))
    spare = np.ones(2, dtype=np.int64)  # X[1], W[1]: the pools are pairs here
    _frames(
        (z, x, rng, fp, ip, coef, predicted, filtered, used),
        (X, W, spare, st, m, tr, theta, P, window, counts),
        (ll, e, cdf, idx, u, cov, L),
    )
    return counts


@njit(cache=True, error_model="numpy")
def _frames(io: tuple, state: tuple, work: tuple) -> None:
    """:func:`run`'s loop over frames.

    On run's arguments and the state it allocated, borrowed: ``run`` holds them all through the
    call.
    """
    z, x, rng, fp, ip, coef, predicted, filtered, used = _borrowed(io)
    X, W, spare, st, m, tr, theta, P, window, counts = _borrowed(state)
    ll, e, cdf, idx, u, cov, L = _borrowed(work)
    T = z.shape[0]
    N = x.shape[0]
    cur = 0
    wc = 0
    start = T
    for k in range(T):
        if math.isfinite(z[k]):
            start = k
            break
    a0, b0 = _bounded(theta, P, ip[I_ACTIVE] != 0, fp)
    for k in range(start):
        predicted[k] = np.nan
        filtered[k, :] = np.nan
        used[k, 0] = a0
        used[k, 1] = b0
    for j in range(N):
        X[0, 0, j] = z[start] + x[j, 0] if start < T else x[j, 0]
        X[0, 1, j] = x[j, 1]
        X[0, 2, j] = x[j, 2]
    for k in range(start, T):
        predicted[k] = _predict_one(
            k == start, X[cur], W[wc], st, theta, P, tr, rng[0], e, fp, ip, coef
        )
        used[k, 0] = st[S_USED_A]
        used[k, 1] = st[S_USED_B]
        cur, wc = _update_one(
            z[k], X, cur, W, wc, spare, st, m, theta, P, window, rng[1], rng[2], counts, ll, e, cdf,
            idx, u, cov, L, fp, ip,
        )
        filtered[k, 0] = m[0]
        filtered[k, 1] = m[1]
        filtered[k, 2] = m[2]
