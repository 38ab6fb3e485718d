"""Slab weights: exact sphere–slab intersection volumes and branch-vector line integrals.

Slices are ``[a_k, b_k)`` with edges ``0, Δs, ..., H`` (uniform in x and z, so only heights matter).

Sphere kernel (Babić; thesis 6.2.1, uniform density over the grain). For a sphere of radius ``R`` centred
at ``y``, the volume fraction below the plane ``y = b`` is, with ``t = (b - y)/R`` clipped to ``[-1, 1]``,

    f(t) = (1 + t)^2 (2 - t) / 4 = 1/2 + 3t/4 - t^3/4          (spherical cap of height R(1+t))

so the fraction inside a slab is ``f((b - y)/R) - f((a - y)/R)``, exact. Its antiderivative,

    F(t) = 0 (t <= -1);  t/2 + 3t^2/8 - t^4/16 + 3/16 (|t| < 1);  t (t >= 1),

gives the branch-vector line integral in closed form: for a contact with ends ``y1``, ``y2 = y1 - l_y``,
``∫_0^1 f((b - y1 + s l_y)/R) ds = R [F((b - y2)/R) - F((b - y1)/R)] / l_y`` (``f`` at the mid-point when
``|l_y| < 1e-7 R``; the error is then below 1e-14).

Point kernel: the same with ``f(t) = 1[t > 0]`` and ``F(t) = max(t, 0)`` (centre counting, and the plain
fraction of the branch segment inside the slab).

Either kernel's weights over all slices sum to the fraction of the sphere (or segment) inside ``[0, H]``:
a particle or contact entirely inside the gap is counted exactly once.
"""
from __future__ import annotations

import numpy as np

_LY_EPS = 1e-7


def f_sphere(t: np.ndarray) -> np.ndarray:
    t = np.clip(t, -1.0, 1.0)
    # 1/2 + 3t/4 - t^3/4, in place (this is the per-frame hot spot)
    u = np.multiply(t, t)
    u *= -0.25
    u += 0.75
    u *= t
    u += 0.5
    return u


def F_sphere(t: np.ndarray) -> np.ndarray:
    tc = np.clip(t, -1.0, 1.0)
    inner = tc / 2 + 3 * tc ** 2 / 8 - tc ** 4 / 16 + 3.0 / 16
    return np.where(t >= 1.0, t, inner)  # inner is 0 at t <= -1 and 1 at t = 1


def f_point(t: np.ndarray) -> np.ndarray:
    return (t > 0).astype(float)


def F_point(t: np.ndarray) -> np.ndarray:
    return np.maximum(t, 0.0)


KERNELS = {"sphere": (f_sphere, F_sphere), "point": (f_point, F_point)}


def slab_weights(edges: np.ndarray, y: np.ndarray, R: np.ndarray | float, kernel: str = "sphere") -> np.ndarray:
    """(n_slices, n_particles) fraction of each particle (kernel) inside each slab."""
    f, _ = KERNELS[kernel]
    below = f((edges[:, None] - y[None, :]) / np.broadcast_to(R, y.shape)[None, :])
    return np.diff(below, axis=0)


def slab_weights_sparse(ds: float, n: int, y: np.ndarray, R: np.ndarray, kernel: str = "sphere"):
    """Same weights as :func:`slab_weights` for uniform slices ``[k ds, (k+1) ds)``, ``k < n``, but only for
    the few slices each particle can touch: returns ``(k, w)``, both ``(n_particles, m)``, with
    ``m = ceil(2 R_max / ds) + 1``; entries outside the gap have ``w = 0`` and ``k`` = -1 (below) or n (above)."""
    f, _ = KERNELS[kernel]
    R = np.broadcast_to(np.asarray(R, dtype=float), y.shape)
    m = int(np.ceil(2.0 * float(R.max()) / ds)) + 1 if y.size else 1
    k0 = np.floor((y - R) / ds).astype(np.int64)
    kk = k0[:, None] + np.arange(m + 1)[None, :]
    e = np.clip(kk, 0, n) * ds  # edges outside [0, H] collapse onto the boundary: zero weight there
    below = f((e - y[:, None]) / R[:, None])
    w = np.diff(below, axis=1)
    k = np.clip(kk[:, :m], -1, n)
    w[(k < 0) | (k >= n)] = 0.0
    return k, w


def accumulate(k: np.ndarray, w: np.ndarray, M: np.ndarray, n: int) -> np.ndarray:
    """``S[s, q] = sum_i sum_j [k_ij = s] w_ij M_iq`` -> (n, n_q).

    The sparse weights are scattered into a dense (n + 2, N) matrix (rows 0 and n + 1 collect the zero
    weights outside the gap; inside it a particle's slices are distinct, so plain assignment is exact)
    and multiplied with ``M`` once (BLAS)."""
    N = k.shape[0]
    W = np.zeros((n + 2, N))
    W[k + 1, np.broadcast_to(np.arange(N)[:, None], k.shape)] = w
    return W[1:n + 1] @ M


def segment_weights(edges: np.ndarray, y1: np.ndarray, y2: np.ndarray, R: np.ndarray | float,
                    kernel: str = "sphere") -> np.ndarray:
    """(n_slices, n_contacts) line integral over the branch segment y1 -> y2 of the kernel inside each slab."""
    f, F = KERNELS[kernel]
    R = np.broadcast_to(np.asarray(R, dtype=float), y1.shape)[None, :]
    ly = (y1 - y2)[None, :]
    e = edges[:, None]
    small = np.abs(ly) < _LY_EPS * R
    with np.errstate(divide="ignore", invalid="ignore"):
        L = R * (F((e - y2[None, :]) / R) - F((e - y1[None, :]) / R)) / np.where(small, 1.0, ly)
    if small.any():
        mid = 0.5 * (y1 + y2)[None, :]
        L = np.where(small, f((e - mid) / R), L)
    return np.diff(L, axis=0)
