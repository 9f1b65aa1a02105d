"""Statistics of a feature over ordered crack levels: trend tests, multiple-comparison correction, effect
sizes with bootstrap confidence intervals, the area under the ROC curve, and the minimum sample size.

Pure numpy/scipy on arrays: ``levels`` (the ordered group of each observation, e.g. the crack level in %)
and ``values`` (one feature value per observation, e.g. one per noise seed).

* Jonckheere-Terpstra test for a monotone trend over ordered groups (Jonckheere, Biometrika 41, 1954;
  Terpstra, Indagationes Math. 14, 1952; Hollander, Wolfe & Chicken, *Nonparametric Statistical
  Methods*, 3rd ed., Wiley 2014, sec. 6.2): ``J = sum_{a<b} #{(i, j): i in group a, j in group b,
  y_i < y_j}`` (+1/2 per tie). Without ties in ``values`` its null distribution is exact: the number of
  arrangements with ``J = k`` is the coefficient of ``q^k`` in the q-multinomial coefficient
  ``[N; n_1, ..., n_g]_q`` (J counts the ordered pairs of a multiset permutation, whose generating
  function that is; Andrews, *The Theory of Partitions*, 1976, ch. 3), so p-values are exact for every
  ``N``. With ties in ``values``: a seeded Monte Carlo permutation test.
* Spearman rank correlation (ranks with ties averaged, Pearson correlation of the ranks, as
  ``scipy.stats.spearmanr``) as the trend's effect size; its permutation p-value is exact (all ``N!``
  orders) for ``N <= 8`` and Monte Carlo otherwise.
* Monte Carlo p-values are ``(b + 1) / (B + 1)`` (Phipson & Smyth, "Permutation p-values should never
  be zero", Stat. Appl. Genet. Mol. Biol. 9, 2010): never 0; at ``b = 0`` it is an upper bound, printed
  as ``p <= ...`` by :func:`format_p`.
* Holm's step-down correction over a family of tests (Holm, "A simple sequentially rejective multiple
  test procedure", Scand. J. Statist. 6, 1979): ``p_(i)^adj = max_{j<=i} min(1, (m - j + 1) p_(j))``.
* Two-sided p-value of an exact discrete test: twice the smaller tail, capped at 1 (the doubling
  convention; Hollander, Wolfe & Chicken sec. 6.2 use it for J, whose null distribution is symmetric).
* AUC of the ROC curve of healthy against cracked = ``P(cracked > healthy) + 1/2 P(tie)`` = the
  Mann-Whitney ``U / (n_h n_c)`` (Hanley & McNeil, Radiology 143, 1982).
* Chance rate of a detection threshold on the AUC (:func:`auc_chance_rate`): with no effect and no ties,
  every one of the ``C(n_h + n_c, n_c)`` orders of the two samples is equally likely and ``U`` (the count
  of cracked-above-healthy pairs) has the null distribution of J for two groups, the coefficients of the
  Gaussian binomial ``[n_h + n_c; n_c]_q`` (Mann & Whitney, Ann. Math. Statist. 18, 1947, whose
  recurrence that is); ``P(AUC >= a) = P(U >= ceil(a n_h n_c))``.
* Bootstrap confidence intervals: percentile intervals (Efron & Tibshirani, *An Introduction to the
  Bootstrap*, 1993, ch. 13), resampling the observations of each group with replacement within the
  group (the seeds are the replicates; the design's levels are kept), seeded.
* Minimum sample size: a family of ``m`` tests can confirm nothing when even the most extreme
  arrangement cannot reach ``alpha`` after Holm: ``m p_min >= alpha``, where ``p_min`` is the exact
  smallest p-value of the design (``2 prod n_i! / N!`` two-sided for J); and a level observed fewer than
  ``min_replicates`` times gives no spread to test against (:func:`minimum_sample_rule`).
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from math import exp, factorial, lgamma

import numpy as np

__all__ = ["TestResult", "jonckheere_terpstra", "spearman", "holm", "auc", "auc_rows", "spearman_rows",
           "bootstrap_ci", "min_attainable_p", "auc_chance_rate",
           "minimum_sample_rule", "format_p", "ALPHA", "MIN_REPLICATES"]

#: significance level of every claim (family-wise, after Holm)
ALPHA = 0.05
#: fewest replicates (noise seeds) per crack level below which a trend is "not testable"
MIN_REPLICATES = 3
_ALTERNATIVES = ("two-sided", "increasing", "decreasing")


@dataclass(frozen=True)
class TestResult:
    """``statistic`` (J or rho), ``p_value``, ``p_is_bound`` (True: the p-value is an upper bound, no
    resample was as extreme), ``method`` ("exact" or "permutation, B = ..."), ``p_min`` (the smallest
    p-value the design and method can give)."""
    statistic: float
    p_value: float
    p_is_bound: bool
    method: str
    p_min: float


def _pair(levels, values, name):
    x = np.asarray(levels, dtype=float).ravel()
    y = np.asarray(values, dtype=float).ravel()
    if x.size != y.size:
        raise ValueError(f"{name}: levels and values must have the same length ({x.size} != {y.size})")
    if x.size < 2 or not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
        raise ValueError(f"{name}: need at least 2 finite (level, value) pairs (got {x.size}; drop NaN first)")
    return x, y


def _alternative(alternative, name):
    if alternative not in _ALTERNATIVES:
        raise ValueError(f"{name}: alternative = {alternative!r}; allowed {list(_ALTERNATIVES)}")
    return alternative


def _rng_resamples(n_resamples, name):
    if isinstance(n_resamples, bool) or not isinstance(n_resamples, (int, np.integer)) or n_resamples < 99:
        raise ValueError(f"{name}: n_resamples = {n_resamples!r}; allowed an integer >= 99")
    return int(n_resamples)


def _group_sizes(x):
    _, counts = np.unique(x, return_counts=True)
    return counts


def _jt_statistic(x, y):
    """J for one arrangement (vectorised over rows of ``y`` if 2-D): pairs with x_i < x_j and y_i < y_j."""
    dx = (x[None, :] > x[:, None])                              # [i, j]: x_i < x_j
    y2 = np.atleast_2d(y)
    dy = (y2[:, None, :] > y2[:, :, None]) + 0.5 * (y2[:, None, :] == y2[:, :, None])
    return (dy * dx[None]).sum(axis=(1, 2))


def _q_binomial(m, r):
    """Coefficients of the Gaussian binomial [m; r]_q (counts of 0/1 words with r ones by inversions)."""
    # [m; r]_q = [m-1; r-1]_q + q^r [m-1; r]_q, a q-analogue of Pascal's rule (Andrews 1976, ch. 3)
    table = {(0, 0): np.array([1.0])}
    for mm in range(1, m + 1):
        for rr in range(max(0, r - (m - mm)), min(mm, r) + 1):
            a = table.get((mm - 1, rr - 1)) if rr >= 1 else None
            b = table.get((mm - 1, rr)) if rr <= mm - 1 else None
            deg = rr * (mm - rr)
            c = np.zeros(deg + 1)
            if a is not None:
                c[:a.size] += a
            if b is not None:
                c[rr:rr + b.size] += b
            table[(mm, rr)] = c
    return table[(m, r)]


@lru_cache(maxsize=64)
def _jt_null_pmf(sizes: tuple):
    """Exact null distribution of J (no ties in the values): pmf over J = 0 .. sum_{a<b} n_a n_b."""
    pmf = np.array([1.0])
    total = 0
    for n in sizes:
        total += int(n)
        pmf = np.convolve(pmf, _q_binomial(total, int(n)))
    return pmf / pmf.sum()


def min_attainable_p(sizes, alternative="two-sided") -> float:
    """Smallest exact p-value of a rank trend test (J, or Spearman against the levels) for groups of the
    given sizes: one arrangement in ``N! / prod n_i!`` is the perfect order, so ``prod n_i! / N!``
    one-sided and twice that two-sided."""
    sizes = [int(n) for n in sizes]
    if len(sizes) < 2 or min(sizes) < 1:
        return 1.0
    log_p = sum(lgamma(n + 1) for n in sizes) - lgamma(sum(sizes) + 1)
    p = exp(log_p)
    return min(1.0, 2 * p if _alternative(alternative, "min_attainable_p") == "two-sided" else p)


def _p_from_null(null_values, weights, observed, alternative):
    """Exact p-value from a discrete null (values, probabilities); two-sided doubles the smaller tail."""
    tol = 1e-9 * max(1.0, abs(observed))
    upper = weights[null_values >= observed - tol].sum()
    lower = weights[null_values <= observed + tol].sum()
    if alternative == "increasing":
        return float(min(1.0, upper))
    if alternative == "decreasing":
        return float(min(1.0, lower))
    return float(min(1.0, 2 * min(upper, lower)))


def _p_permutation(stat_fn, x, y, observed, alternative, n_resamples, seed):
    rng = np.random.default_rng(seed)
    b_up = b_lo = 0
    tol = 1e-9 * max(1.0, abs(observed))
    done = 0
    while done < n_resamples:
        chunk = min(1000, n_resamples - done)
        perm = rng.permuted(np.broadcast_to(y, (chunk, y.size)), axis=1)
        t = stat_fn(x, perm)
        b_up += int(np.sum(t >= observed - tol))
        b_lo += int(np.sum(t <= observed + tol))
        done += chunk
    up, lo = (b_up + 1) / (n_resamples + 1), (b_lo + 1) / (n_resamples + 1)
    if alternative == "increasing":
        p, b = up, b_up
    elif alternative == "decreasing":
        p, b = lo, b_lo
    else:
        p, b = min(1.0, 2 * min(up, lo)), min(b_up, b_lo)
    return float(p), b == 0, 1.0 / (n_resamples + 1) * (2 if alternative == "two-sided" else 1)


def jonckheere_terpstra(levels, values, *, alternative="two-sided", n_resamples=9999, seed=0) -> TestResult:
    """Jonckheere-Terpstra test of a monotone trend of ``values`` over the ordered ``levels``.

    ``alternative``: "increasing" (values rise with the level), "decreasing", or "two-sided". Exact null
    distribution when the values have no ties (any size); a seeded permutation test with ``n_resamples``
    otherwise. ``statistic`` is J (pairs in rising order, ties 1/2); its null mean is
    ``(N^2 - sum n_i^2) / 4``.
    """
    x, y = _pair(levels, values, "jonckheere_terpstra")
    alternative = _alternative(alternative, "jonckheere_terpstra")
    sizes = _group_sizes(x)
    if sizes.size < 2:
        raise ValueError(f"jonckheere_terpstra: need at least 2 distinct levels (got {sizes.size})")
    j = float(_jt_statistic(x, y)[0])
    if np.unique(y).size == y.size:
        pmf = _jt_null_pmf(tuple(int(n) for n in sizes))
        p = _p_from_null(np.arange(pmf.size, dtype=float), pmf, j, alternative)
        return TestResult(j, p, False, "exact", min_attainable_p(sizes, alternative))
    B = _rng_resamples(n_resamples, "jonckheere_terpstra")
    p, bound, floor = _p_permutation(_jt_statistic, x, y, j, alternative, B, seed)
    return TestResult(j, p, bound, f"permutation, B = {B}", max(floor, min_attainable_p(sizes, alternative)))


def _ranks(a):
    from scipy.stats import rankdata

    return rankdata(a, axis=-1)


def _spearman_rho(x, y):
    rx = _ranks(x)
    rx = rx - rx.mean()
    ry = _ranks(np.atleast_2d(y))
    ry = ry - ry.mean(axis=-1, keepdims=True)
    den = np.sqrt((rx ** 2).sum() * (ry ** 2).sum(axis=-1))
    with np.errstate(invalid="ignore", divide="ignore"):
        return (ry @ rx) / den


def spearman(levels, values, *, alternative="two-sided", n_resamples=9999, seed=0) -> TestResult:
    """Spearman's rho of ``values`` against ``levels`` with a permutation p-value: exact (every one of the
    ``N!`` orders) for ``N <= 8``, else ``n_resamples`` seeded permutations. NaN rho (and p = 1) when
    either variable is constant."""
    from itertools import permutations

    x, y = _pair(levels, values, "spearman")
    alternative = _alternative(alternative, "spearman")
    rho = float(_spearman_rho(x, y)[0])
    if not np.isfinite(rho):
        return TestResult(np.nan, 1.0, False, "undefined (a constant variable)", 1.0)
    if y.size <= 8:
        perms = y[np.array(list(permutations(range(y.size))))]
        null = _spearman_rho(x, perms)
        w = np.full(null.size, 1.0 / null.size)
        p = _p_from_null(null, w, rho, alternative)
        return TestResult(rho, p, False, "exact", 1.0 / factorial(y.size) * (2 if alternative == "two-sided" else 1))
    B = _rng_resamples(n_resamples, "spearman")
    # permuting the values permutes their ranks, and the rank norms do not change: rho of a permutation is
    # a dot product with the centred ranks of the levels (no ranking per permutation)
    rx, ry = _ranks(x) - (x.size + 1) / 2, _ranks(y)
    den = np.sqrt((rx ** 2).sum() * ((ry - ry.mean()) ** 2).sum())
    p, bound, floor = _p_permutation(lambda _, perm: (perm - ry.mean()) @ rx / den, x, ry, rho, alternative, B,
                                     seed)
    return TestResult(rho, p, bound, f"permutation, B = {B}", floor)


def holm(p_values) -> np.ndarray:
    """Holm-adjusted p-values of a family (NaN entries are not part of the family and stay NaN)."""
    p = np.asarray(p_values, dtype=float)
    out = np.full(p.shape, np.nan)
    ok = np.isfinite(p)
    if np.any((p[ok] < 0) | (p[ok] > 1)):
        raise ValueError("holm: p-values must lie in [0, 1]")
    q = p[ok]
    m = q.size
    if m == 0:
        return out
    order = np.argsort(q, kind="stable")
    adj = np.minimum(1.0, np.maximum.accumulate((m - np.arange(m)) * q[order]))
    res = np.empty(m)
    res[order] = adj
    out[ok] = res
    return out


def auc(healthy, cracked) -> float:
    """Area under the ROC curve of ``cracked`` scored above ``healthy``: P(c > h) + 1/2 P(c = h)
    (the Mann-Whitney U over ``n_h n_c``; 0.5 = no separation, 1 = every cracked value above every
    healthy one, 0 = every one below)."""
    h = np.asarray(healthy, dtype=float).ravel()
    c = np.asarray(cracked, dtype=float).ravel()
    if h.size == 0 or c.size == 0 or not (np.all(np.isfinite(h)) and np.all(np.isfinite(c))):
        raise ValueError(f"auc: need at least one finite value in each class (got {h.size} healthy, {c.size} "
                         "cracked; drop NaN first)")
    return float(((c[:, None] > h[None, :]).sum() + 0.5 * (c[:, None] == h[None, :]).sum()) / (h.size * c.size))


def auc_chance_rate(threshold, n_healthy, n_cracked) -> float:
    """P(AUC >= ``threshold``) for a feature with no effect (exchangeable samples, no ties) and
    ``n_healthy`` against ``n_cracked`` records: the rate at which a detection rule "AUC >= threshold"
    fires by chance. The AUC's resolution on these sizes is ``1 / (n_healthy n_cracked)``."""
    for name, n in (("n_healthy", n_healthy), ("n_cracked", n_cracked)):
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
            raise ValueError(f"auc_chance_rate: {name} = {n!r}; allowed an integer >= 1")
    if not (isinstance(threshold, (int, float, np.floating)) and 0.0 <= threshold <= 1.0):
        raise ValueError(f"auc_chance_rate: threshold = {threshold!r}; allowed a number in [0, 1]")
    pmf = _jt_null_pmf((int(n_healthy), int(n_cracked)))       # over U = 0 .. n_h n_c
    u_min = int(np.ceil(threshold * n_healthy * n_cracked - 1e-9))
    return float(pmf[u_min:].sum())


def auc_rows(levels, values, *, healthy, cracked):
    """:func:`auc` of level ``cracked`` against level ``healthy`` for every row of ``values`` (rows =
    resamples, columns = the observations whose levels ``levels`` gives); vectorised for the bootstrap."""
    x = np.asarray(levels, dtype=float)
    y = np.atleast_2d(np.asarray(values, dtype=float))
    h, c = y[:, x == healthy], y[:, x == cracked]
    if h.shape[1] == 0 or c.shape[1] == 0:
        raise ValueError(f"auc_rows: no observation at level {healthy!r} or {cracked!r}")
    gt = (c[:, :, None] > h[:, None, :]).sum(axis=(1, 2))
    eq = (c[:, :, None] == h[:, None, :]).sum(axis=(1, 2))
    return (gt + 0.5 * eq) / (h.shape[1] * c.shape[1])


def spearman_rows(levels, values):
    """Spearman's rho of every row of ``values`` against ``levels`` (NaN where a row is constant)."""
    x = np.asarray(levels, dtype=float)
    return _spearman_rho(x, np.asarray(values, dtype=float))


def bootstrap_ci(levels, values, statistic, *, n_boot=2000, level=0.95, seed=0):
    """Percentile bootstrap interval of ``statistic(levels, values)``, resampling the values of each level
    with replacement within the level (seeded: ``numpy.random.default_rng(seed)``).

    ``statistic(levels, values_2d)`` returns one value per row of ``values_2d`` (e.g.
    :func:`spearman_rows`, or :func:`auc_rows` with its levels bound). Returns ``(estimate, low, high)``;
    resamples where the statistic is undefined (NaN) are left out, and the interval is (NaN, NaN) when
    fewer than half of them are defined."""
    x, y = _pair(levels, values, "bootstrap_ci")
    if not 0 < level < 1:
        raise ValueError(f"bootstrap_ci: level = {level!r}; allowed 0 < level < 1")
    if isinstance(n_boot, bool) or not isinstance(n_boot, (int, np.integer)) or n_boot < 100:
        raise ValueError(f"bootstrap_ci: n_boot = {n_boot!r}; allowed an integer >= 100")
    rng = np.random.default_rng(seed)
    est = float(np.asarray(statistic(x, y[None, :])).ravel()[0])
    groups = [np.flatnonzero(x == v) for v in np.unique(x)]
    idx = np.concatenate([g[rng.integers(0, g.size, size=(n_boot, g.size))] for g in groups], axis=1)
    xs = np.concatenate([x[g] for g in groups])
    stats = np.asarray(statistic(xs, y[idx]), dtype=float).ravel()
    stats = stats[np.isfinite(stats)]
    if stats.size < n_boot / 2:
        return est, np.nan, np.nan
    lo, hi = np.quantile(stats, [(1 - level) / 2, (1 + level) / 2])
    return est, float(lo), float(hi)


def minimum_sample_rule(sizes, family_size, *, alpha=ALPHA, min_replicates=MIN_REPLICATES, alternative="two-sided"):
    """Whether a family of ``family_size`` trend tests on groups of ``sizes`` can confirm anything.

    Returns ``(ok, reason)``: not testable with fewer than 2 levels, with a level observed fewer than
    ``min_replicates`` times (no spread over seeds to test against), or when the smallest attainable
    Holm-adjusted p-value ``family_size * p_min`` (:func:`min_attainable_p`) is not below ``alpha``."""
    sizes = [int(n) for n in sizes]
    if len(sizes) < 2:
        return False, f"{len(sizes)} crack level(s): a trend needs at least 2"
    if min(sizes) < min_replicates:
        return False, (f"{min(sizes)} replicate(s) per crack level, fewer than {min_replicates} (noise seeds "
                       "per level and load)")
    p_floor = family_size * min_attainable_p(sizes, alternative)
    if p_floor >= alpha:
        return False, (f"the smallest attainable Holm-adjusted p-value ({family_size} tests x "
                       f"{min_attainable_p(sizes, alternative):.2g}) is not below alpha = {alpha:g}")
    return True, ""


def format_p(p, is_bound=False, digits=2) -> str:
    """``p = 0.012``, or ``p <= 1e-04`` for an upper bound; never ``p = 0`` (an exact p below 1e-300 prints
    as ``p < 1e-300``)."""
    if not np.isfinite(p):
        return "p = n/a"
    if is_bound:
        return f"p <= {p:.{digits - 1}e}" if p < 1e-3 else f"p <= {p:.{digits}g}"
    if p < 1e-300:
        return "p < 1e-300"
    return f"p = {p:.{digits - 1}e}" if p < 1e-3 else f"p = {p:.{digits}g}"
