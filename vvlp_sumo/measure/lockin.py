"""Coherent (lock-in / single-bin DFT) estimates of each quadrant's complex tone amplitude.

For a window of N samples at f_s, zeta_q = j (2/N) sum_k r_q[k] exp(-j 2 pi f_e t_k), so that a
noiseless tone a sin(2 pi f_e t - phi) gives zeta = a exp(-j phi) (whole number of cycles).
Noise adds an independent complex Gaussian with variance 2 sigma_s^2 / N per component.

Two fidelities produce the same quantities (PHYSICS.md 4):

* :func:`waveform_lockin` synthesises the sampled quadrant currents (linearly varying amplitude
  and delay across the window), adds sampled noise and runs the DFT; it also returns the
  survey's mean-of-angles phase of the summed signal when asked.
* :func:`analytic_lockin` draws zeta directly from its sampling distribution (window-average
  amplitude and phase); no per-sample work.
"""

from __future__ import annotations

import numpy as np
import scipy.fft as sp_fft

from ..jit import inline_kernel, kernel
from .signals import LinkSignals

#: Largest number of (link x channel x sample) noise values drawn at once [values] (4 M float32:
#: 16 MB, the noise of 100 links at a 1 ms window; the samples themselves are never stored).
_WAVEFORM_CHUNK_VALUES = 4_000_000


def analytic_noise(rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
    """The standard normals of n links' quadrant lock-in estimates: (real parts (n, 4),
    imaginary parts (n, 4)), drawn in that order."""
    return rng.standard_normal((n, 4)), rng.standard_normal((n, 4))


def analytic_lockin(sig: LinkSignals, rng: np.random.Generator, single_channel: bool) -> tuple[np.ndarray, np.ndarray]:
    """Draw (zeta_quadrants (n, 4), zeta_range (n,)) from their sampling distribution
    (:func:`quadrant_estimate_at`; the measurement stage draws the same inside its own pass).

    ``zeta_range`` is the sum over quadrants, or with ``single_channel`` an independent front end
    that carries the whole link amplitude (the survey's ES1 set-up).
    """
    n = sig.amplitude_a.shape[0]
    noise_re, noise_im = analytic_noise(rng, n)
    zq, zr = np.empty((n, 4), complex), np.empty(n, complex)
    _draw_quadrants(sig.amplitude_mid_a, sig.phase_mid_rad, sig.lockin_var_per_component_a2, noise_re, noise_im, zq, zr)
    if not single_channel:
        return zq, zr
    sd1 = np.sqrt(sig.single_lockin_var_per_component_a2)
    z1 = (
        sig.amplitude_total_a * np.exp(-1j * sig.phase_mid_rad)
        + (rng.standard_normal(n) + 1j * rng.standard_normal(n)) * sd1
    )
    return zq, z1


@inline_kernel
def quadrant_estimate_at(amp_a, cos_phase, sin_phase, var_a2, noise_re, noise_im):
    """One quadrant's lock-in estimate zeta = amp exp(-j phase) + sqrt(var) (noise_re + j
    noise_im) as (real, imaginary) [A]: window-average amplitude and phase, independent
    Gaussian noise of variance ``var`` per component."""
    sd = np.sqrt(var_a2)
    return amp_a * cos_phase + noise_re * sd, amp_a * -sin_phase + noise_im * sd


@kernel
def _draw_quadrants(amp_a, phase_rad, var_a2, noise_re, noise_im, zq, zr):
    """zq[i, q] = :func:`quadrant_estimate_at`; zr[i] = sum_q zq[i, q] (the summed range signal)."""
    for i in range(amp_a.shape[0]):
        c, s = np.cos(phase_rad[i]), np.sin(phase_rad[i])
        total_re = total_im = 0.0
        for q in range(4):
            re, im = quadrant_estimate_at(amp_a[i, q], c, s, var_a2[i, q], noise_re[i, q], noise_im[i, q])
            zq[i, q] = complex(re, im)
            total_re += re
            total_im += im
        zr[i] = complex(total_re, total_im)


def waveform_lockin(
    sig: LinkSignals, rng: np.random.Generator, single_channel: bool, mean_of_angles: bool
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Synthesise the sampled currents and estimate (zeta_quadrants, zeta_range, phase_moa).

    Links go in chunks of at most :data:`_WAVEFORM_CHUNK_VALUES` noise samples; each chunk's
    noise is drawn at once (float32: the noise is a random quantity, its single-precision
    rounding 6e-8 of a std) and :func:`_synthesise` forms every sample and its lock-in sums in one
    pass, without arrays of the samples themselves (except the summed signal for
    ``mean_of_angles``). ``phase_moa`` is the survey's range phase (SURVEY_PRESET.md 9): both the
    received range signal and the ego's reference tone made analytic by zeroing the lower
    half-spectrum, then the mean over samples of angle(z1 conj(z2)); NaN unless
    ``mean_of_angles``.
    """
    n_links = sig.amplitude_a.shape[0]
    n = sig.n_samples
    t = np.arange(n) / sig.adc_rate_hz
    w = 2 * np.pi * sig.tone_frequency_hz
    frac = t / sig.window_s
    cos_wt, sin_wt = np.cos(w * t), np.sin(w * t)
    n_channels = 5 if single_channel else 4
    chunk = max(1, _WAVEFORM_CHUNK_VALUES // (n_channels * n))
    zq = np.empty((n_links, 4), complex)
    zr = np.empty(n_links, complex)
    moa = np.full(n_links, np.nan)
    sd = np.sqrt(sig.noise_var_per_sample_a2)
    sd1 = np.sqrt(sig.single_noise_var_per_sample_a2) if single_channel else np.zeros(n_links)
    if mean_of_angles:
        z2 = np.conj(analytic_signal(sin_wt))
    # the samples' noise from a child generator seeded by ``rng`` (one draw): SFC64 makes normals
    # ~25 % faster than the default PCG64, and they are most of the waveform's cost
    noise_rng = np.random.Generator(np.random.SFC64(rng.integers(0, 2**63)))
    for lo in range(0, n_links, chunk):
        s = slice(lo, min(lo + chunk, n_links))
        m = s.stop - s.start
        noise = noise_rng.standard_normal((m, n_channels, n), dtype=np.float32)
        r_range = np.empty((m, n) if mean_of_angles else (0, 0), np.float32)
        _synthesise(
            sig.amplitude_a[s],
            sig.delay_s[s],
            sd[s],
            sd1[s],
            w,
            cos_wt,
            sin_wt,
            frac,
            noise,
            single_channel,
            zq[s],
            zr[s],
            r_range,
        )
        if mean_of_angles:
            moa[s] = -np.mean(np.angle(analytic_signal(r_range) * z2), axis=-1)
    return zq, zr, moa


def analytic_signal(x: np.ndarray) -> np.ndarray:
    """The analytic signal of real samples along the last axis, as ``scipy.signal.hilbert``
    computes it (the spectrum's negative frequencies zeroed, the positive ones doubled), from a
    real FFT, in the precision of ``x`` (float32 for the waveform's summed signal: twice as
    fast, its 1e-7 rounding far below the noise)."""
    n = x.shape[-1]
    spectrum = sp_fft.rfft(x, axis=-1)
    gain = np.zeros(n // 2 + 1, x.dtype)
    gain[0] = 1.0
    gain[1 : (n + 1) // 2] = 2.0
    if n % 2 == 0:
        gain[n // 2] = 1.0
    full = np.zeros(x.shape[:-1] + (n,), spectrum.dtype)
    full[..., : n // 2 + 1] = spectrum * gain
    return sp_fft.ifft(full, axis=-1)


@kernel
def _synthesise(amp_a, delay_s, sd, sd1, w, cos_wt, sin_wt, frac, noise, single, zq, zr, r_range):
    """For each link i: quadrant q's samples r_q[k] = a_q[k] sin(w t_k - phi[k]) + sd[i, q]
    noise[i, q, k], with a_q and the round-trip phase phi = 2 w tau linear across the window
    (``amp_a`` (m, 2, 4) and ``delay_s`` (m, 2) at its ends, ``frac`` = t / T_w), and their lock-in
    estimates zq[i, q] = j (2/N) sum_k r_q[k] exp(-j w t_k); zr[i] the same of the summed
    quadrants, or with ``single`` of one front end carrying the whole amplitude with noise
    sd1[i] noise[i, 4, k]. The summed signal goes to r_range[i] when that array has rows.

    The tone's phase advances by the same step each sample, so cos/sin phi follow a rotation
    recurrence (relative error ~1e-12 over 10^5 samples) instead of two trigonometric calls per
    sample."""
    n = frac.shape[0]
    keep = r_range.shape[0] > 0
    for i in range(amp_a.shape[0]):
        p0, p1 = 2 * w * delay_s[i, 0], 2 * w * delay_s[i, 1]
        step = (p1 - p0) * (frac[1] - frac[0]) if n > 1 else 0.0
        c, s_ = np.cos(p0 + (p1 - p0) * frac[0]), np.sin(p0 + (p1 - p0) * frac[0])
        cd, sd_step = np.cos(step), np.sin(step)
        acc_c = np.zeros(5)
        acc_s = np.zeros(5)
        for k in range(n):
            # sin(w t - phi) = sin(w t) cos(phi) - cos(w t) sin(phi)
            tone = sin_wt[k] * c - cos_wt[k] * s_
            total = 0.0
            clean = 0.0
            for q in range(4):
                a = amp_a[i, 0, q] + (amp_a[i, 1, q] - amp_a[i, 0, q]) * frac[k]
                r = a * tone + sd[i, q] * noise[i, q, k]
                acc_c[q] += r * cos_wt[k]
                acc_s[q] += r * sin_wt[k]
                total += r
                clean += a * tone
            if single:
                total = clean + sd1[i] * noise[i, 4, k]
                acc_c[4] += total * cos_wt[k]
                acc_s[4] += total * sin_wt[k]
            if keep:
                r_range[i, k] = total
            c, s_ = c * cd - s_ * sd_step, s_ * cd + c * sd_step
        zsum = 0j
        for q in range(4):
            z = complex(2.0 / n * acc_s[q], 2.0 / n * acc_c[q])
            zq[i, q] = z
            zsum += z
        zr[i] = complex(2.0 / n * acc_s[4], 2.0 / n * acc_c[4]) if single else zsum
