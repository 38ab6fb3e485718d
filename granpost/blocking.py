"""Correlation-aware standard errors: Flyvbjerg–Petersen reblocking, streaming, for ratio estimators too.

Time series of additive per-frame vectors ``a_t`` (sums over particles/contacts) are pushed one frame at a
time. At blocking level ``k`` the series is cut into blocks of ``2**k`` consecutive frames; for every
complete block the block mean of ``a`` is formed and mapped through the (non-linear) estimator
``g`` (e.g. ``u = S_mv / S_m``); the spread of ``g`` over the blocks of level ``k`` gives the naive standard
error ``se_k = sqrt(var_k / (n_k - 1))`` of the mean of the block estimates. For correlated data ``se_k``
grows with ``k`` up to a plateau (Flyvbjerg & Petersen, J. Chem. Phys. 91, 461 (1989)); the plateau is
located with the criterion of Lee et al. (Phys. Rev. E 83, 066706 (2011)), as in pyblock: the smallest
block size ``B = 2**k`` with ``B**3 > 2 n (se_k / se_0)**4``. If no level qualifies with at least
``min_blocks`` blocks, the largest estimate among levels with ``>= min_blocks`` blocks is used and the
element is flagged ``converged = False``.

The reported value is ``g`` of the grand mean of ``a`` (ratios formed after time averaging); its error is
the blocked error of the ratio of block means, ``se_k`` at the chosen level. The effective number of
independent samples is ``n_eff = s_0**2 / se**2`` where ``s_0**2`` is the frame-level variance of ``g``
(``n_eff = n`` for uncorrelated frames; capped at ``n``, since for heavy-tailed ratios the frame-level
variance can exceed what the blocks show). Memory is O(log2 n) copies of ``a`` and of ``g``'s output.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np


@dataclass
class BlockResult:
    value: np.ndarray
    err: np.ndarray
    n_eff: np.ndarray
    level: np.ndarray  # chosen blocking level per element
    converged: np.ndarray  # bool per element
    n_frames: int
    se_levels: np.ndarray  # (n_levels, ...) naive se per level (diagnostics)


class _Level:
    __slots__ = ("pending", "n", "sum", "sum2", "count")

    def __init__(self):
        self.pending = None  # sum of a over the first half of a block at this level
        self.n = 0
        self.sum = None
        self.sum2 = None
        self.count = None


class StreamingBlocker:
    """Push per-frame additive vectors ``a`` (any fixed shape); ``g(mean_a) -> ndarray`` the estimator."""

    def __init__(self, g: Callable[[np.ndarray], np.ndarray] | None = None, max_levels: int = 40):
        self.g = g if g is not None else (lambda a: a)
        self.levels: list[_Level] = []
        self.total = None
        self.n = 0
        self.max_levels = max_levels

    def _record(self, k: int, mean_a: np.ndarray) -> None:
        while len(self.levels) <= k:
            self.levels.append(_Level())
        lev = self.levels[k]
        with np.errstate(all="ignore"):
            gv = np.asarray(self.g(mean_a), dtype=float)
        ok = np.isfinite(gv)
        gz = np.where(ok, gv, 0.0)
        if lev.sum is None:
            lev.sum = np.zeros_like(gz)
            lev.sum2 = np.zeros_like(gz)
            lev.count = np.zeros(gz.shape, dtype=np.int64)
        lev.sum += gz
        lev.sum2 += gz * gz
        lev.count += ok
        lev.n += 1
        # combine into the next level
        if k + 1 < self.max_levels:
            if lev.pending is None:
                lev.pending = mean_a.copy()
            else:
                merged = 0.5 * (lev.pending + mean_a)
                lev.pending = None
                self._record(k + 1, merged)

    def push(self, a: np.ndarray) -> None:
        a = np.asarray(a, dtype=float)
        self.total = a.copy() if self.total is None else self.total + a
        self.n += 1
        self._record(0, a)

    def mean(self) -> np.ndarray:
        return self.total / self.n

    def result(self, min_blocks: int = 8) -> BlockResult:
        if self.n == 0:
            raise ValueError("no frames pushed")
        with np.errstate(all="ignore"):
            value = np.asarray(self.g(self.mean()), dtype=float)
            nl = len(self.levels)
            se = np.full((nl,) + value.shape, np.nan)
            nb = np.zeros((nl,) + value.shape)
            for k, lev in enumerate(self.levels):
                c = lev.count.astype(float)
                m = lev.sum / c
                var = (lev.sum2 / c - m * m) * c / (c - 1.0)
                var = np.where(var < 0, 0.0, var)  # round-off
                se[k] = np.sqrt(var / c)
                nb[k] = c
            se0 = se[0]
            var0 = se0 ** 2 * nb[0]
            n = nb[0]
            chosen = np.full(value.shape, -1, dtype=int)
            for k in range(nl):
                B = 2.0 ** k
                cond = (B ** 3 > 2.0 * n * (se[k] / se0) ** 4) & (nb[k] >= min_blocks) & (chosen < 0)
                chosen = np.where(cond, k, chosen)
            converged = chosen >= 0
            # fallback: largest se among levels with enough blocks (conservative)
            valid = (nb >= min_blocks) & np.isfinite(se)
            se_fb = np.where(valid, se, -np.inf).max(axis=0)
            lvl_fb = np.where(valid, se, -np.inf).argmax(axis=0)
            kk = np.where(converged, chosen, lvl_fb)
            err = np.take_along_axis(se, kk[None, ...], axis=0)[0] if nl else np.full(value.shape, np.nan)
            err = np.where(converged, err, se_fb)
            err = np.where(np.isfinite(err), err, np.nan)
            # exactly constant series (e.g. a field identically zero): se0 == 0 -> err 0
            zero = se0 == 0
            err = np.where(zero, 0.0, err)
            converged = converged | zero
            n_eff = np.minimum(np.where(err > 0, var0 / err ** 2, n), n)
        return BlockResult(value, err, n_eff, kk, converged, self.n, se)


def reblock(x: np.ndarray, min_blocks: int = 8) -> BlockResult:
    """Blocked mean and standard error of a time series ``x`` (first axis = time)."""
    b = StreamingBlocker()
    for row in np.asarray(x, dtype=float):
        b.push(row)
    return b.result(min_blocks)
