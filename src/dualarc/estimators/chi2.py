"""The chi-square distribution's ``ppf``, ``cdf`` and ``isf`` as :data:`scipy.stats.chi2`
computes them, from :mod:`scipy.special` alone.

``scipy.stats`` costs some 47 MiB of resident memory when imported (its hundred
distributions, the array-API layer), ``scipy.special`` some 26 MiB; the filter needs three
functions of one distribution (its gates, the NEES and NIS bands), so every path through the
filter, a long log's included, carries the lighter import.  The values are those of
``scipy.stats.chi2`` to the last bit (``rv_continuous`` calls the same special functions and
applies ``* scale + loc`` with scale 1 and loc 0; ``tests/test_chi2.py`` compares them over a
grid): ``ppf(q, df) = 2 gammaincinv(df / 2, q)``, ``cdf(x, df) = chdtr(df, x)``,
``isf(q, df) = chdtri(df, q)``; the edges as scipy's: ``ppf(0) = 0``, ``ppf(1) = inf``,
``cdf`` 0 at ``x <= 0`` and 1 at ``x = inf``, ``isf(1) = 0``, ``isf(0) = inf``; NaN for ``q``
outside [0, 1] or ``df <= 0``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy import special

__all__ = ["chi2"]


def _out(values: np.ndarray) -> Any:
    return values[()] if values.ndim == 0 else values


class _Chi2:
    """``chi2.ppf``, ``chi2.cdf`` and ``chi2.isf`` (arguments as scipy's, broadcast)."""

    def ppf(self, q: Any, df: Any) -> Any:
        """Quantile: the ``x`` with ``P(X <= x) = q``."""
        q, df = np.broadcast_arrays(np.asarray(q, dtype=float), np.asarray(df, dtype=float))
        out = np.full(q.shape, np.nan)
        ok = df > 0
        out[ok & (q == 0)] = 0.0
        out[ok & (q == 1)] = np.inf
        inner = ok & (q > 0) & (q < 1)
        out[inner] = 2 * special.gammaincinv(df[inner] / 2, q[inner])
        return _out(out)

    def cdf(self, x: Any, df: Any) -> Any:
        """``P(X <= x)``."""
        x, df = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(df, dtype=float))
        out = np.full(x.shape, np.nan)
        ok = (df > 0) & ~np.isnan(x)
        out[ok & (x <= 0)] = 0.0
        out[ok & (x == np.inf)] = 1.0
        inner = ok & (x > 0) & (x < np.inf)
        out[inner] = special.chdtr(df[inner], x[inner])
        return _out(out)

    def isf(self, q: Any, df: Any) -> Any:
        """Inverse survival function: the ``x`` with ``P(X > x) = q``."""
        q, df = np.broadcast_arrays(np.asarray(q, dtype=float), np.asarray(df, dtype=float))
        out = np.full(q.shape, np.nan)
        ok = df > 0
        out[ok & (q == 1)] = 0.0
        out[ok & (q == 0)] = np.inf
        inner = ok & (q > 0) & (q < 1)
        out[inner] = special.chdtri(df[inner], q[inner])
        return _out(out)


#: The chi-square distribution (``chi2.ppf(q, df)``, ``chi2.cdf(x, df)``, ``chi2.isf(q, df)``).
chi2 = _Chi2()
