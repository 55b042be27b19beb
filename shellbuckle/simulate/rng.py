"""A counter-free, checkpointable random number generator for numba kernels: xoshiro256** + polar normals.

numba's own np.random state cannot be saved or restored, so a run could not be
resumed bit for bit.  Here the whole state is four uint64 words (``state``, a
numpy array), advanced in place; saving it with the trajectory and loading it
back continues the same stream.  Seeds are expanded with splitmix64 (Vigna's
recommendation for xoshiro).
"""

from __future__ import annotations

import numba
import numpy as np

_M64 = (1 << 64) - 1


def seed_state(seed: int) -> np.ndarray:
    """Four uint64 words from an integer seed (splitmix64), never all zero."""
    if not isinstance(seed, (int, np.integer)) or isinstance(seed, bool) or seed < 0:
        raise ValueError(f"seed = {seed!r}: must be an integer >= 0")
    z = int(seed) & _M64
    out = []
    for _ in range(4):
        z = (z + 0x9E3779B97F4A7C15) & _M64
        x = z
        x = ((x ^ (x >> 30)) * 0xBF58476D1CE4E5B9) & _M64
        x = ((x ^ (x >> 27)) * 0x94D049BB133111EB) & _M64
        out.append(x ^ (x >> 31))
    return np.array(out, dtype=np.uint64)


@numba.njit(cache=True, inline="always")
def _rotl(x, k):
    return (x << np.uint64(k)) | (x >> np.uint64(64 - k))


@numba.njit(cache=True)
def next_u64(s):
    """xoshiro256** step on the state array s (modified in place)."""
    result = _rotl(s[1] * np.uint64(5), 7) * np.uint64(9)
    t = s[1] << np.uint64(17)
    s[2] ^= s[0]
    s[3] ^= s[1]
    s[1] ^= s[2]
    s[0] ^= s[3]
    s[2] ^= t
    s[3] = _rotl(s[3], 45)
    return result


@numba.njit(cache=True)
def next_uniform(s):
    """Uniform double in [0, 1) from the top 53 bits."""
    return float(next_u64(s) >> np.uint64(11)) * (1.0 / 9007199254740992.0)


@numba.njit(cache=True)
def fill_normal(s, out):
    """Fill out (1-D float64) with standard normal deviates (Marsaglia's polar method, pairs)."""
    n = out.size
    i = 0
    while i < n:
        u = 2.0 * next_uniform(s) - 1.0
        v = 2.0 * next_uniform(s) - 1.0
        r = u * u + v * v
        if r >= 1.0 or r == 0.0:
            continue
        f = np.sqrt(-2.0 * np.log(r) / r)
        out[i] = u * f
        if i + 1 < n:
            out[i + 1] = v * f
        i += 2
