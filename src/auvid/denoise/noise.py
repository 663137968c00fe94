"""Noise models for the thresholds and the risk estimate: white + first-order Gauss-Markov.

Sensor noise on velocity logs is not white: a DVL's bias drifts, which a first-order Gauss-Markov
process (std ``sigma_c``, correlation time ``tau``) models beside the white part (std ``sigma_w``):
``Sigma = sigma_w^2 I + sigma_c^2 G``, ``G_kl = rho^|k-l|``, ``rho = exp(-1 / tau)`` (tau in
samples; the process ``auvid simulate`` draws). In the wavelet domain the white part has about the
same variance at every level, while the drift's grows towards the coarse levels and the
approximation. A threshold and a risk estimate that assume white noise are mis-scaled exactly where
the drift is; this module gives, exactly, what both need.

Exact, deterministic: the transform is linear, ``w = W y`` (analysis) and ``x_hat = R eta(w)``
(synthesis), so every coefficient's noise variance is ``(W Sigma W^T)_ii`` and the risk estimate's
weights are ``(W Sigma R)_ii``. Both follow from the analysis rows (the transform of the identity:
column ``k`` of ``W`` is ``W e_k``) and the synthesis columns (the reconstruction of each unit
coefficient), with ``G`` applied by the AR(1) filter and its transpose. They depend only on the
signal length, basis, boundary mode and ``tau``, not on the data, and are cached per
``(n, basis, mode, tau)``. Cost: sparse, ``O(n L F)`` per key (``L`` levels, ``F`` the filter
length): the single-level operators come from a few probes (interior columns are shifts), the
rows and columns are their sparse products, and ``G`` is applied on each row's window.

The white part is estimated from the data (MAD of the finest orthonormal details); the drift is
not identifiable from one short record (at the fine levels only ``sigma_c^2 / tau`` shows, at the
coarse levels the manoeuvre dominates), so ``sigma_c`` and ``tau`` come from the sensor's
specification (datasheet, an Allan variance of a stationary record, or the simulator's settings).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import pywt
from scipy import sparse
from scipy.signal import lfilter

from auvid.denoise.thresholds import mad_sigma

NOISE_WAVELET = "db4"  # orthonormal, 4 vanishing moments: its finest details are noise, not signal


def white_variance(y: np.ndarray) -> np.ndarray:
    """Per-row white-noise variance from the finest orthonormal detail coefficients (MAD)."""
    _, d1 = pywt.dwt(y, NOISE_WAVELET, mode="symmetric", axis=-1)
    return mad_sigma(d1) ** 2


def gauss_markov(rng: np.random.Generator, shape, tau_samples: float) -> np.ndarray:
    """Stationary unit-variance first-order Gauss-Markov rows: ``g[i] = rho g[i-1] + sqrt(1 -
    rho^2) e[i]``, ``rho = exp(-1 / tau_samples)``, ``g[0] ~ N(0, 1)``."""
    if tau_samples <= 0:
        raise ValueError(f"Gauss-Markov correlation time must be > 0 samples, got {tau_samples}")
    rho = np.exp(-1.0 / tau_samples)
    scale = np.sqrt(1.0 - rho * rho)
    e = rng.standard_normal(shape)
    e[..., 0] /= scale  # so that g[0] = e[0]: stationary from the first sample
    return lfilter([scale], [1.0, -rho], e, axis=-1)


def _gm_cov(v: np.ndarray, tau_samples: float) -> np.ndarray:
    """``v G`` (rows of ``v``) for the unit Gauss-Markov covariance ``G_kl = rho^|k-l|``: ``G = L
    L^T`` with ``L`` the filter of :func:`gauss_markov` (lower triangular; its transpose runs
    backwards)."""
    rho = np.exp(-1.0 / tau_samples)
    scale = np.sqrt(1.0 - rho * rho)
    back = lfilter([scale], [1.0, -rho], v[..., ::-1], axis=-1)[..., ::-1].copy()
    back[..., 0] /= scale * scale
    return lfilter([scale], [1.0, -rho], back, axis=-1)


@dataclass(frozen=True)
class UnitStats:
    """Per coefficient, for unit white noise (``white_*``) and unit Gauss-Markov noise (``gm_*``,
    None without a drift model): the variance ``(W Sigma W^T)_ii`` (``*_var``) and the risk
    weight ``(W Sigma R)_ii`` (``*_gain``). ``detail[j]``: level ``j + 1``, finest first (the same
    at every depth); ``approx[L - 1]``: the approximation of a depth-``L`` transform."""

    white_var_detail: list[np.ndarray]
    white_gain_detail: list[np.ndarray]
    white_var_approx: list[np.ndarray]
    white_gain_approx: list[np.ndarray]
    gm_var_detail: list[np.ndarray] | None = None
    gm_gain_detail: list[np.ndarray] | None = None
    gm_var_approx: list[np.ndarray] | None = None
    gm_gain_approx: list[np.ndarray] | None = None


def _level_operator(apply, m_in: int, step_in: int, step_out: int, margin: int,
                    keep: int | None = None, transpose: bool = False) -> list[sparse.csr_array]:
    """The matrices of the single-level linear maps ``apply`` (rows of length ``m_in`` to a list
    of row blocks) as sparse ``(m_out, m_in)`` arrays, from a few probes instead of the identity;
    ``keep``: only the first ``keep`` outputs; ``transpose``: the transposed matrices.

    Away from the boundary extension a single-level map is shift invariant: moving the input unit
    by ``step_in`` moves its output by ``step_out`` (``dwt``: 2 -> 1, ``idwt``: 1 -> 2). So only the
    ``margin`` columns at either end and ``step_in`` representative interior columns are
    transformed; the interior columns are shifts of the representatives. Checked on a random row
    (``M x == apply(x)``); a map that does not pass, or a short one, is built from the identity.
    """
    def build(parts, m_out: int) -> sparse.csr_array:
        rows, cols, vals = (np.concatenate(p) for p in zip(*parts, strict=True))
        m_out = m_out if keep is None else min(keep, m_out)
        ok = rows < m_out
        rows, cols, vals = rows[ok], cols[ok], vals[ok]
        if transpose:
            return sparse.csr_array((vals, (cols, rows)), shape=(m_in, m_out))
        return sparse.csr_array((vals, (rows, cols)), shape=(m_out, m_in))

    def dense() -> list[sparse.csr_array]:
        mats = []
        for out in apply(np.eye(m_in)):
            c, r = np.nonzero(out)
            mats.append(build([(r, c, out[c, r])], out.shape[-1]))
        return mats

    if m_in <= 2 * margin + 2 * step_in:
        return dense()
    edge = np.r_[0:margin, m_in - margin:m_in]
    reps = np.arange(margin, margin + step_in)
    probes = np.zeros((edge.size + step_in, m_in))
    probes[np.arange(edge.size + step_in), np.r_[edge, reps]] = 1.0
    k = np.arange(margin, m_in - margin)  # interior columns
    mats = []
    for out in apply(probes):
        m_out = out.shape[-1]
        er, ec = np.nonzero(out[:edge.size])
        parts = [(ec, edge[er], out[er, ec])]  # column edge[er] has its entry at row ec
        for r in range(step_in):
            kr = k[(k - margin) % step_in == r]
            nz = np.flatnonzero(out[edge.size + r])
            at = nz[None, :] + ((kr - margin) // step_in * step_out)[:, None]
            if at.size and at.max() >= m_out:
                return dense()
            parts.append((at.ravel(), np.repeat(kr, nz.size), np.tile(out[edge.size + r, nz],
                                                                      kr.size)))
        mats.append(build(parts, m_out))
    x = np.sin(np.arange(m_in) * 0.7 + 0.3) + np.cos(np.arange(m_in) * 0.013)  # a generic row
    for mat, out in zip(mats, apply(x[None, :]), strict=True):
        got = x @ mat if transpose else mat @ x
        want = out[0, :got.size]
        if np.abs(got - want).max() > 1e-12 * (np.abs(want).max() + 1.0):
            return dense()
    return mats


@lru_cache(maxsize=64)
def _dwt_operators(m_in: int, basis: str, mode: str) -> list[sparse.csr_array]:
    """``[A, D]``: the single-level ``dwt`` of a length-``m_in`` row (approximation, details)."""
    wavelet = pywt.Wavelet(basis)
    return _level_operator(lambda x: pywt.dwt(x, wavelet, mode=mode, axis=-1), m_in, 2, 1,
                           wavelet.dec_len + 2)  # the extension reaches dec_len - 1 samples in


@lru_cache(maxsize=64)
def _idwt_operators(m: int, keep: int, basis: str, mode: str) -> list[sparse.csr_array]:
    """``[U^T, V^T]``: the single-level ``idwt`` of ``m`` approximation / detail coefficients,
    its output cut to ``keep`` samples, transposed."""
    wavelet = pywt.Wavelet(basis)
    return _level_operator(lambda x: (pywt.idwt(x, None, wavelet, mode=mode, axis=-1),
                                      pywt.idwt(None, x, wavelet, mode=mode, axis=-1)),
                           m, 1, 2, wavelet.rec_len // 2 + 2, keep=keep, transpose=True)


def _cascade(n: int, basis: str, mode: str) -> tuple[list, list, list, list]:
    """Sparse analysis rows and synthesis columns of every level of a length-``n`` transform to
    its deepest level: ``(rows_d, rows_a, syn_d, syn_a)``, each a list over levels (finest first)
    of ``(m_j, n)`` arrays (the synthesis transposed: row ``i`` is ``R e_i``).

    Analysis: ``W_d[j] = D_j A_{j-1} ... A_1``, ``W_a[j] = A_j ... A_1`` with ``A_j``, ``D_j`` the
    single-level ``dwt``. Synthesis as ``waverec`` runs it: level ``j``'s ``idwt`` (``U_j`` from
    the approximation, ``V_j`` from the details) with its output cut to the next level's length
    (``m_{j-1}``, ``m_0 = n``): ``Q_j = Q_{j-1} U_j[:m_{j-1}]``, ``Q_0 = I``; a detail of level
    ``j`` is reconstructed by ``Q_{j-1} V_j[:m_{j-1}]``, the approximation of depth ``j`` by ``Q_j``
    (kept transposed: ``Q_j^T = U_j[:m_{j-1}]^T Q_{j-1}^T``).
    """
    wavelet = pywt.Wavelet(basis)
    depth = max(1, pywt.dwt_max_level(n, wavelet.dec_len))
    rows_d, rows_a, syn_d, syn_a = [], [], [], []
    m_prev, w_a, q_t = n, None, None
    for _ in range(depth):
        a_op, d_op = _dwt_operators(m_prev, basis, mode)
        m = a_op.shape[0]
        u_t, v_t = _idwt_operators(m, m_prev, basis, mode)
        rows_d.append(d_op if w_a is None else d_op @ w_a)
        w_a = a_op if w_a is None else a_op @ w_a
        rows_a.append(w_a)
        syn_d.append(v_t if q_t is None else v_t @ q_t)
        q_t = u_t if q_t is None else u_t @ q_t
        syn_a.append(q_t)
        m_prev = m
    return rows_d, rows_a, syn_d, syn_a


def _windows(rows: sparse.csr_array, syn: sparse.csr_array) -> tuple[np.ndarray, np.ndarray]:
    """Row ``i`` of ``rows`` and of ``syn`` on a common window of consecutive samples that holds
    both supports (row-wise start ``lo_i``, common width): ``(m, width)`` dense arrays."""
    spans = []
    for mat in (rows, syn):
        mat.sum_duplicates()
        count = np.diff(mat.indptr)
        lo, hi = np.full(mat.shape[0], mat.shape[1]), np.full(mat.shape[0], -1)
        has = count > 0
        lo[has], hi[has] = mat.indices[mat.indptr[:-1][has]], mat.indices[mat.indptr[1:][has] - 1]
        spans.append((lo, hi))
    lo = np.minimum(spans[0][0], spans[1][0])
    lo = np.where(lo > rows.shape[1] - 1, 0, lo)
    width = int(max(1, (np.maximum(spans[0][1], spans[1][1]) - lo).max() + 1))
    out = []
    for mat in (rows, syn):
        dense = np.zeros((mat.shape[0], width))
        at = np.repeat(np.arange(mat.shape[0]), np.diff(mat.indptr))
        dense[at, mat.indices - lo[at]] = mat.data
        out.append(dense)
    return out[0], out[1]


@lru_cache(maxsize=256)
def unit_stats(n: int, basis: str, mode: str, tau_samples: float | None = None) -> UnitStats:
    """Exact :class:`UnitStats` of a length-``n`` signal to its deepest level (``dwt_max_level``,
    at least 1), from the sparse analysis rows and synthesis columns (:func:`_cascade`).

    ``(W W^T)_ii`` and ``(W R)_ii`` are sums over the supports. The drift's ``G`` is Toeplitz, so
    ``w_i^T G w_i`` and ``w_i^T G r_i`` only need ``G`` on a window that holds both supports
    (its principal block, the same ``rho^|k-l|``), applied there by :func:`_gm_cov`. Cost:
    ``O(n L F)`` per key (``F`` the filter length) instead of dense ``n x n`` passes; the tests
    compare it with the explicit matrices.
    """
    rows_d, rows_a, syn_d, syn_a = _cascade(n, basis, mode)

    def stats(rows: sparse.csr_array, syn: sparse.csr_array) -> tuple:
        r, s = _windows(rows, syn)
        wv, wg = np.einsum("ik,ik->i", r, r), np.einsum("ik,ik->i", r, s)
        if tau_samples is None:
            return wv, wg, None, None
        rg = _gm_cov(r, tau_samples)  # rows of W G on the window
        return wv, wg, np.einsum("ik,ik->i", rg, r), np.einsum("ik,ik->i", rg, s)

    det = [stats(r, s) for r, s in zip(rows_d, syn_d, strict=True)]
    app = [stats(r, s) for r, s in zip(rows_a, syn_a, strict=True)]
    pick = lambda parts, k: [p[k] for p in parts] if tau_samples is not None or k < 2 else None  # noqa: E731
    return UnitStats(pick(det, 0), pick(det, 1), pick(app, 0), pick(app, 1),
                     pick(det, 2), pick(det, 3), pick(app, 2), pick(app, 3))


@dataclass
class LevelNoise:
    """The noise model of rows of one length: variances and risk weights per coefficient.

    ``white_var``, ``colored_var``: ``(rows,)`` variance of the white and the Gauss-Markov part
    (None: white only); ``stats``: the exact unit statistics (:func:`unit_stats`).
    """

    n: int
    white_var: np.ndarray
    colored_var: np.ndarray | None
    stats: UnitStats

    def _mix(self, white: list[np.ndarray], gm: list[np.ndarray] | None, j: int) -> np.ndarray:
        out = self.white_var[:, None] * white[j][None, :]
        if self.colored_var is not None:
            out = out + self.colored_var[:, None] * gm[j][None, :]
        return out

    def var_detail(self, j: int) -> np.ndarray:
        """``(rows, m_j)`` noise variance of each detail coefficient of level ``j + 1``."""
        return self._mix(self.stats.white_var_detail, self.stats.gm_var_detail, j)

    def gain_detail(self, j: int) -> np.ndarray:
        """``(rows, m_j)`` ``(W Sigma R)_ii`` on detail level ``j + 1`` (the SURE weights)."""
        return self._mix(self.stats.white_gain_detail, self.stats.gm_gain_detail, j)

    def gain_approx(self, level: int) -> np.ndarray:
        """``(rows, m)`` ``(W Sigma R)_ii`` on the approximation of a depth-``level`` transform."""
        return self._mix(self.stats.white_gain_approx, self.stats.gm_gain_approx, level - 1)

    def sigma(self) -> list[np.ndarray]:
        """Per detail level the noise std ``s_j`` (``(rows, 1)``): root mean variance of the
        level's coefficients."""
        return [np.sqrt(np.mean(self.var_detail(j), axis=-1, keepdims=True))
                for j in range(len(self.stats.white_var_detail))]

    @property
    def trace(self) -> np.ndarray:
        """``(rows,)`` ``tr(Sigma) = n (sigma_w^2 + sigma_c^2)``."""
        cv = 0.0 if self.colored_var is None else self.colored_var
        return self.n * (self.white_var + cv)


def level_noise(n: int, basis: str, mode: str, white_var: np.ndarray,
                colored_var: np.ndarray | None = None,
                tau_samples: float | None = None) -> LevelNoise:
    """The noise model of length-``n`` rows with white variance ``white_var`` and Gauss-Markov
    variance ``colored_var`` (per row; ``None`` or all zero: white only) of correlation time
    ``tau_samples``. Exact and deterministic (:func:`unit_stats`, cached)."""
    white_var = np.asarray(white_var, dtype=float)
    if colored_var is None or not np.any(np.asarray(colored_var) > 0):
        return LevelNoise(n, white_var, None, unit_stats(n, basis, mode, None))
    if tau_samples is None or not tau_samples > 0:
        raise ValueError(f"Gauss-Markov correlation time must be > 0 samples, got {tau_samples}")
    return LevelNoise(n, white_var, np.asarray(colored_var, dtype=float),
                      unit_stats(n, basis, mode, float(tau_samples)))
