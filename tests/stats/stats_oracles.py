"""Plain-loop transcriptions of the published algorithms, kept apart from rlci's code."""

from __future__ import annotations

import math

import numpy as np


def algorithm1_quantile(sorted_values: list[float], probability: float) -> float:
    """Algorithm 1 lines 9-10 for level p: j = floor(B p + (p+1)/3), r = ... - j (1-based)."""
    b = len(sorted_values)
    position = b * probability + (probability + 1.0) / 3.0
    j = math.floor(position)
    r = position - j
    if j == b:
        return sorted_values[b - 1]
    return (1.0 - r) * sorted_values[j - 1] + r * sorted_values[j]


def resample_means(q: np.ndarray, starts: np.ndarray, block_length: int) -> list[float]:
    """Algorithm 1 lines 2-7: T*_i = mean of the concatenation of the picked blocks."""
    blocks = [q[k : k + block_length] for k in range(len(q) - block_length + 1)]
    means = []
    for picks in starts:
        resample = np.concatenate([blocks[int(k)] for k in picks])
        means.append(float(sum(resample)) / len(resample))
    return means


def basic_interval(q: np.ndarray, starts: np.ndarray, block_length: int, alpha: float):
    """(low, high) of the paper's interval: 2 mean - T*_{1-alpha/2}, 2 mean - T*_{alpha/2}."""
    t_star = sorted(resample_means(q, starts, block_length))
    mean = float(np.mean(q))
    high = 2.0 * mean - algorithm1_quantile(t_star, alpha / 2.0)
    low = 2.0 * mean - algorithm1_quantile(t_star, 1.0 - alpha / 2.0)
    return low, high


def percentile_interval(q: np.ndarray, starts: np.ndarray, block_length: int, alpha: float):
    """(T*_{alpha/2}, T*_{1-alpha/2})."""
    t_star = sorted(resample_means(q, starts, block_length))
    return (
        algorithm1_quantile(t_star, alpha / 2.0),
        algorithm1_quantile(t_star, 1.0 - alpha / 2.0),
    )


def studentized_interval(q: np.ndarray, starts: np.ndarray, block_length: int, alpha: float):
    """Goetze-Kuensch block-studentized percentile-t, one resample at a time."""
    n, bl = len(q), block_length
    block_means = [float(np.mean(q[k : k + bl])) for k in range(n - bl + 1)]
    centre = sum(block_means) / len(block_means)
    t_star = []
    for picks in starts:
        u = [block_means[int(k)] for k in picks]
        m = len(u)
        mean_star = sum(u) / m
        var_star = bl * sum((x - mean_star) ** 2 for x in u) / m
        t_star.append(math.sqrt(m * bl) * (mean_star - centre) / math.sqrt(var_star))
    t_star.sort()
    mean = float(np.mean(q))
    e = q - mean
    var = sum(e[t] * e[t] for t in range(n)) / n
    for k in range(1, bl):
        var += 2.0 * (1.0 - k / bl) * sum(e[t] * e[t + k] for t in range(n - k)) / n
    se = math.sqrt(var / n)
    return (
        mean - algorithm1_quantile(t_star, 1.0 - alpha / 2.0) * se,
        mean - algorithm1_quantile(t_star, alpha / 2.0) * se,
    )


def politis_white(x: np.ndarray, d_factor: float = 4.0 / 3.0) -> float:
    """Politis-White (2004) b_opt, PPW (2009) D = d_factor sigma^4: 4/3 for the
    circular/moving block bootstrap (D_CB), 2 for the stationary bootstrap (D_SB)."""
    n = len(x)
    e = x - x.mean()
    kn = max(5, int(math.log10(n)))
    m_max = min(math.ceil(math.sqrt(n)) + kn, n - 1)
    gamma = [sum(e[t] * e[t + k] for t in range(n - k)) / n for k in range(m_max + 1)]
    rho = [abs(g) / gamma[0] for g in gamma]
    critical = 2.0 * math.sqrt(math.log10(n) / n)
    m_hat = None
    for first in range(1, m_max - kn + 1):
        if all(rho[k] < critical for k in range(first, first + kn)):
            m_hat = first
            break
    big_m = min(2 * m_hat, m_max) if m_hat is not None else m_max

    def flat_top(t: float) -> float:
        return 1.0 if abs(t) <= 0.5 else max(0.0, 2.0 * (1.0 - abs(t)))

    g = sum(2 * flat_top(k / big_m) * k * gamma[k] for k in range(1, big_m + 1))
    sigma2 = gamma[0] + sum(2 * flat_top(k / big_m) * gamma[k] for k in range(1, big_m + 1))
    b = (2 * g * g / (d_factor * sigma2 * sigma2)) ** (1 / 3) * n ** (1 / 3)
    return min(b, math.ceil(min(3 * math.sqrt(n), n / 3)))


def ar1(rng: np.random.Generator, reps: int, n: int, phi: float, burn: int = 100) -> np.ndarray:
    """AR(1) x_t = phi x_{t-1} + (Exp(1) - 1) after a burn-in: mean 0, skewed innovations."""
    innovations = rng.exponential(1.0, (reps, n + burn)) - 1.0
    x = np.zeros((reps, n + burn))
    for t in range(1, n + burn):
        x[:, t] = phi * x[:, t - 1] + innovations[:, t]
    return x[:, burn:]
