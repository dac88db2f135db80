"""The waveform fidelity's synthesis (vvlp_sumo.measure.lockin, PHYSICS.md 4) against the model
it implements, written out sample by sample here: quadrant q carries a_q[k] sin(w t_k - phi[k])
+ n_q[k] (amplitude and round-trip phase linear across the window, white noise of variance v_q
per sample), zeta_q = j (2/N) sum_k r_q[k] exp(-j w t_k), and the range signal is the sum of the
quadrants (or one front end with its own noise).

The synthesis adds the noise as the lock-in sums' exact distribution instead of summing 4 N
samples, so its check is a distributional one: the sample covariance of the outputs, whitened by
the model's exact covariance, must be the identity. For n draws a whitened sample variance has
std sqrt(2 / n) and a covariance sqrt(1 / n); z from Bonferroni over the matrix's entries for a
false alarm below 1e-3 per test.
"""

import numpy as np
import pytest
from scipy.signal import hilbert
from scipy.stats import norm

from vvlp_sumo.measure.lockin import _gram_cholesky, _synthesise, hilbert_transform

N_SAMPLES = 40  # a short window keeps the exact covariance small and the draws cheap
CYCLES = 3.3  # not a whole number: the lock-in's cos and sin are then correlated (l10 != 0)
W = 2 * np.pi * CYCLES  # [rad per window], with the window 1 s long: t_k = k / N_SAMPLES
T = np.arange(N_SAMPLES) / N_SAMPLES
VAR_Q = np.array([1.0, 0.2, 3.0, 0.6])  # unequal per-quadrant noise variances [A^2]
KEPT = (0, 7, 21, 39)  # range samples whose covariance with the lock-in sums is checked


def synthesise(amp_a, delay_s, var_q, single, keep, rng, sd_single=0.7):
    """Run the kernel on m links; returns (zq, zr, r_range)."""
    m = amp_a.shape[0]
    sd_range = np.full(m, sd_single) if single else np.sqrt(var_q.sum(axis=1))
    shape = (m, N_SAMPLES) if keep else (0, 0)
    zq, zr = np.empty((m, 4), complex), np.empty(m, complex)
    r_range = np.empty(shape, np.float32)
    _synthesise(
        amp_a, delay_s, var_q, sd_range, W, np.cos(W * T), np.sin(W * T), T,
        _gram_cholesky(np.cos(W * T), np.sin(W * T)),
        rng.standard_normal(shape, dtype=np.float32), rng.standard_normal((m, 5, 2)), single,
        zq, zr, r_range,
    )  # fmt: skip
    return zq, zr, r_range


@pytest.mark.parametrize("single", [False, True])
def test_noiseless_tone_matches_the_sample_by_sample_model(single):
    rng = np.random.default_rng(3)
    m = 50
    amp = rng.uniform(0.1, 2.0, (m, 2, 4))
    delay = rng.uniform(0.0, 0.3, (m, 2)) / W  # round-trip phase 2 w tau up to 0.6 rad
    zq, zr, r_range = synthesise(amp, delay, np.zeros((m, 4)), single, True, rng, sd_single=0.0)
    a = amp[:, 0, :, None] + (amp[:, 1, :, None] - amp[:, 0, :, None]) * T  # (m, 4, N)
    phi = 2 * W * (delay[:, :1] + (delay[:, 1:] - delay[:, :1]) * T)  # (m, N)
    r_q = a * np.sin(W * T - phi)[:, None, :]
    ref = 1j * (2 / N_SAMPLES) * (r_q * np.exp(-1j * W * T)).sum(axis=-1)
    np.testing.assert_allclose(zq, ref, rtol=0, atol=1e-12)
    np.testing.assert_allclose(zr, ref.sum(axis=1), rtol=0, atol=1e-12)
    np.testing.assert_allclose(r_range, r_q.sum(axis=1), rtol=0, atol=1e-6)  # float32 samples


def exact_covariance(single, keep, sd_single=0.7):
    """The model's covariance of (Re, Im of zeta_q for q = 0..3; with a single front end Re, Im
    of zeta_range; range samples KEPT when kept), from the per-sample noise written out: each
    output is a linear map of the independent noise samples n_q[k] (and the front end's own)."""
    c, s = np.cos(W * T), np.sin(W * T)
    rows = []  # coefficients over the noise samples: 4 quadrants x N, then the front end's N
    for q in range(4):
        for basis in (s, c):  # Re zeta = (2/N) sum r sin, Im zeta = (2/N) sum r cos
            row = np.zeros((5, N_SAMPLES))
            row[q] = 2 / N_SAMPLES * basis
            rows.append(row)
    if single:
        for basis in (s, c):
            row = np.zeros((5, N_SAMPLES))
            row[4] = 2 / N_SAMPLES * basis
            rows.append(row)
    if keep:
        for k in KEPT:
            row = np.zeros((5, N_SAMPLES))
            if single:
                row[4, k] = 1.0
            else:
                row[:4, k] = 1.0
            rows.append(row)
    a = np.array(rows).reshape(len(rows), -1)
    var = np.repeat(np.append(VAR_Q, sd_single**2), N_SAMPLES)
    return (a * var) @ a.T


@pytest.mark.parametrize("single", [False, True])
@pytest.mark.parametrize("keep", [True, False])
def test_noise_has_the_sample_by_sample_models_covariance(single, keep):
    m = 20000
    zq, zr, r_range = synthesise(
        np.zeros((m, 2, 4)), np.zeros((m, 2)), np.tile(VAR_Q, (m, 1)), single, keep, np.random.default_rng(5)
    )
    cols = [part for q in range(4) for part in (zq[:, q].real, zq[:, q].imag)]
    if single:
        cols += [zr.real, zr.imag]
    else:  # the summed quadrants' estimate is their sum, noise included
        np.testing.assert_allclose(zr, zq.sum(axis=1), rtol=0, atol=1e-12)
    if keep:
        cols += [r_range[:, k].astype(float) for k in KEPT]
        # the lock-in of the kept range samples is the range estimate (float32 samples)
        lockin = 1j * (2 / N_SAMPLES) * (r_range * np.exp(-1j * W * T)).sum(axis=1)
        np.testing.assert_allclose(lockin, zr, rtol=0, atol=1e-5)
    x = np.array(cols)
    chol = np.linalg.cholesky(exact_covariance(single, keep))
    white = np.linalg.solve(chol, x)
    cov = white @ white.T / m  # zero-mean noise: no mean subtracted
    d = cov.shape[0]
    z = norm.isf(1e-3 / (2 * d * (d + 1) / 2))
    tol = np.where(np.eye(d, dtype=bool), z * np.sqrt(2 / m), z * np.sqrt(1 / m))
    assert np.all(np.abs(cov - np.eye(d)) < tol), np.round(cov - np.eye(d), 3)


@pytest.mark.parametrize("n", [64, 65])
def test_hilbert_transform_is_the_analytic_signals_imaginary_part(n):
    """Against scipy.signal.hilbert, for even N (a Nyquist bin) and odd N."""
    x = np.random.default_rng(2).standard_normal((3, n))
    np.testing.assert_allclose(hilbert_transform(x), hilbert(x).imag, rtol=0, atol=1e-12)
