"""Coherent (lock-in / single-bin DFT) estimates of each quadrant's complex tone amplitude.

For a window of N samples at f_s, zeta_q = j (2/N) sum_k r_q[k] exp(-j 2 pi f_e t_k), so that a
noiseless tone a sin(2 pi f_e t - phi) gives zeta = a exp(-j phi) (whole number of cycles).
Noise adds an independent complex Gaussian with variance 2 sigma_s^2 / N per component.

Two fidelities produce the same quantities (PHYSICS.md 4):

* :func:`waveform_lockin` synthesises the sampled quadrant tones (linearly varying amplitude
  and delay across the window) and runs the DFT, with the noise of each sample of the summed
  range signal when the survey's mean-of-angles phase reads it and the lock-in sums' noise from
  its exact joint distribution with those samples.
* :func:`analytic_lockin` draws zeta directly from its sampling distribution (window-average
  amplitude and phase); no per-sample work.
"""

from __future__ import annotations

import numpy as np
import scipy.fft as sp_fft

from ..jit import inline_kernel, kernel
from ..normals import standard_normals
from .signals import LinkSignals

#: Largest number of (link x sample) range-signal samples synthesised at once [values] (250 k
#: float32: 1 MB each of noise, samples and each mean-of-angles temporary, 250 links at a 1 ms
#: window; measured 1.5x faster than 1 M, whose temporaries no longer stay in the cache).
_WAVEFORM_CHUNK_VALUES = 250_000


def analytic_noise(rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
    """The standard normals of n links' quadrant lock-in estimates: (real parts (n, 4),
    imaginary parts (n, 4)), drawn in that order."""
    noise = standard_normals(rng, (2, n, 4))  # (one call: all real parts, then all imaginary)
    return noise[0], noise[1]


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
    noise = standard_normals(rng, (2, n))  # (real parts, then imaginary parts)
    z1 = sig.amplitude_total_a * np.exp(-1j * sig.phase_mid_rad) + (noise[0] + 1j * noise[1]) * sd1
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

    The tone of every sample is synthesised (amplitude and delay linear across the window) and
    projected on the lock-in's cos/sin; the noise enters where it is exact to add it
    (:func:`_synthesise`): per sample in the range signal that the mean of angles reads sample by
    sample, and in the quadrants' lock-in sums from its exact joint distribution with those
    samples (the lock-in is linear, so the sum of N noise samples times cos/sin is a Gaussian
    with the samples' Gram matrix as covariance). Without ``mean_of_angles`` no sample is kept
    and every noise term is drawn as a lock-in sum (10 normals per link).

    Links go in chunks of at most :data:`_WAVEFORM_CHUNK_VALUES` range samples, each chunk's
    noise drawn at once (float32: the noise is a random quantity, its single-precision
    rounding 6e-8 of a std). ``phase_moa`` is the survey's range phase (SURVEY_PRESET.md 9): both
    the received range signal and the ego's reference tone made analytic (z = x + j H x, the
    lower half-spectrum zeroed: :func:`hilbert_transform`), then the mean over samples of
    angle(z1 conj(z2)); NaN unless ``mean_of_angles``.
    """
    n_links = sig.amplitude_a.shape[0]
    n = sig.n_samples
    t = np.arange(n) / sig.adc_rate_hz
    w = 2 * np.pi * sig.tone_frequency_hz
    frac = t / sig.window_s
    cos_wt, sin_wt = np.cos(w * t), np.sin(w * t)
    gram_chol = _gram_cholesky(cos_wt, sin_wt)
    chunk = max(1, _WAVEFORM_CHUNK_VALUES // n)
    zq = np.empty((n_links, 4), complex)
    zr = np.empty(n_links, complex)
    moa = np.full(n_links, np.nan)
    var_q = np.ascontiguousarray(sig.noise_var_per_sample_a2, float)
    var_range = sig.single_noise_var_per_sample_a2 if single_channel else var_q.sum(axis=1)
    sd_range = np.sqrt(var_range)
    if mean_of_angles:  # the ego's reference tone sin(w t) and its Hilbert transform
        ref = sin_wt.astype(np.float32)
        ref_h = hilbert_transform(ref)
    # the noise from a child generator seeded by ``rng`` (one draw): SFC64 makes normals ~25 %
    # faster than the default PCG64, and the samples' normals are most of the waveform's cost
    noise_rng = np.random.Generator(np.random.SFC64(rng.integers(0, 2**63)))
    for lo in range(0, n_links, chunk):
        s = slice(lo, min(lo + chunk, n_links))
        m = s.stop - s.start
        shape = (m, n) if mean_of_angles else (0, 0)
        range_noise = noise_rng.standard_normal(shape, dtype=np.float32)
        sums_noise = standard_normals(noise_rng, (m, 5, 2))
        r_range = np.empty(shape, np.float32)
        _synthesise(
            sig.amplitude_a[s],
            sig.delay_s[s],
            var_q[s],
            sd_range[s],
            w,
            cos_wt,
            sin_wt,
            frac,
            gram_chol,
            range_noise,
            sums_noise,
            single_channel,
            zq[s],
            zr[s],
            r_range,
        )
        if mean_of_angles:  # the angle of (r + j H r) conj(ref + j H ref), sample by sample
            h = hilbert_transform(r_range)
            re = r_range * ref
            re += h * ref_h
            im = h * ref
            im -= r_range * ref_h
            moa[s] = -np.mean(np.arctan2(im, re), axis=-1)
    return zq, zr, moa


def _gram_cholesky(cos_wt: np.ndarray, sin_wt: np.ndarray) -> np.ndarray:
    """(l00, l10, l11): the lower Cholesky factor of the Gram matrix [[sum cos^2, sum cos sin],
    [sum cos sin, sum sin^2]] of the window's lock-in references, so that L (z0, z1) for
    standard normals z is distributed as (sum_k n_k cos_k, sum_k n_k sin_k) for unit-variance
    white noise n_k (N / 2 on the diagonal for a whole number of cycles; a singular Gram, e.g.
    one sample at t = 0, gives l11 = 0)."""
    gcc, gcs, gss = cos_wt @ cos_wt, cos_wt @ sin_wt, sin_wt @ sin_wt
    l00 = np.sqrt(gcc)
    l10 = gcs / l00 if l00 > 0 else 0.0
    return np.array([l00, l10, np.sqrt(max(gss - l10 * l10, 0.0))])


def hilbert_transform(x: np.ndarray) -> np.ndarray:
    """The Hilbert transform of real samples along the last axis: the imaginary part of their
    analytic signal as ``scipy.signal.hilbert`` computes it (whose real part is ``x`` itself),
    i.e. the spectrum times -j at the positive frequencies with the DC and (even N) Nyquist bins
    zeroed, by a real FFT and its real inverse (half the work of the complex inverse), in the
    precision of ``x`` (float32 for the waveform's summed signal: its 1e-7 rounding far below
    the noise)."""
    n = x.shape[-1]
    spectrum = sp_fft.rfft(x, axis=-1)
    gain = np.full(n // 2 + 1, -1j, spectrum.dtype)
    gain[0] = 0.0
    if n % 2 == 0:
        gain[n // 2] = 0.0
    spectrum *= gain
    return sp_fft.irfft(spectrum, n, axis=-1)


@inline_kernel
def _noise_sums_at(sd, gram_chol, z0, z1):
    """(sum_k n_k cos_k, sum_k n_k sin_k) of white noise of std ``sd`` per sample, from two
    standard normals: sd L (z0, z1) with L the Gram matrix's Cholesky factor (l00, l10, l11)."""
    return sd * gram_chol[0] * z0, sd * (gram_chol[1] * z0 + gram_chol[2] * z1)


@kernel
def _synthesise(
    amp_a, delay_s, var_q, sd_range, w, cos_wt, sin_wt, frac, gram_chol,  # the window's signals
    range_noise, sums_noise, single,  # standard normals: (m, N) per range sample, (m, 5, 2) per sum
    zq, zr, r_range,  # out
):  # fmt: skip
    """For each link i: quadrant q's samples r_q[k] = a_q[k] sin(w t_k - phi[k]) + n_q[k], with
    a_q and the round-trip phase phi = 2 w tau linear across the window (``amp_a`` (m, 2, 4) and
    ``delay_s`` (m, 2) at its ends, ``frac`` = t / T_w) and white noise of variance
    ``var_q[i, q]`` per sample; their lock-in estimates zq[i, q] = j (2/N) sum_k r_q[k]
    exp(-j w t_k); zr[i] the same of the summed quadrants, or with ``single`` of one front end
    carrying the whole tone with its own noise of std ``sd_range[i]`` (= sqrt(sum_q var_q) for
    the summed quadrants). The range signal's samples go to r_range[i] when that array has rows.

    The tone's projections are summed sample by sample (sum_k a_q[k] tone_k cos_k = a_q,start
    sum tone cos + (a_q,end - a_q,start) sum frac tone cos, four sums per link); the tone's
    phase advances by the same step each sample, so cos/sin phi follow a rotation recurrence
    (relative error ~1e-12 over 10^5 samples) instead of two trigonometric calls per sample.

    The noise, exactly in distribution and with N + 10 normals per link instead of 4 N:

    * the range signal's noise sd_range z_k per sample from ``range_noise`` when samples are
      kept; else only its lock-in sums, L z with L the Gram matrix's Cholesky factor
      (``gram_chol``, :func:`_gram_cholesky`) and z = sums_noise[i, 4];
    * the quadrants' noise sums: u_q = sqrt(var_q) L sums_noise[i, q], independent copies; with
      a single front end they are the sums themselves (independent of the range channel);
      summed quadrants share the range signal's noise S = sum_q n_q, and
      n_q = (var_q / V) S + e_q with e independent of S (V = sum_q var_q, Cov(e_q, e_r) =
      var_q delta_qr - var_q var_r / V), so the sums are (var_q / V) (sums of S) + u_q -
      (var_q / V) sum_r u_r, which has exactly that covariance and the same sum as S's."""
    n = frac.shape[0]
    keep = r_range.shape[0] > 0
    u = np.empty((4, 2))  # the quadrants' independent noise sums (cos, sin) of one link
    for i in range(amp_a.shape[0]):
        p0, p1 = 2 * w * delay_s[i, 0], 2 * w * delay_s[i, 1]
        step = (p1 - p0) * (frac[1] - frac[0]) if n > 1 else 0.0
        c, s_ = np.cos(p0 + (p1 - p0) * frac[0]), np.sin(p0 + (p1 - p0) * frac[0])
        cd, sd_step = np.cos(step), np.sin(step)
        a0 = da = 0.0  # the summed tone amplitude at the start and its change [A]
        for q in range(4):
            a0 += amp_a[i, 0, q]
            da += amp_a[i, 1, q] - amp_a[i, 0, q]
        tc = ts = fc = fs = 0.0  # sum tone cos, sum tone sin, sum frac tone cos, sum frac tone sin
        nc = ns = 0.0  # the range noise's sums (standard units)
        for k in range(n):
            # sin(w t - phi) = sin(w t) cos(phi) - cos(w t) sin(phi)
            tone = sin_wt[k] * c - cos_wt[k] * s_
            tc += tone * cos_wt[k]
            ts += tone * sin_wt[k]
            fc += frac[k] * tone * cos_wt[k]
            fs += frac[k] * tone * sin_wt[k]
            if keep:
                z = range_noise[i, k]
                r_range[i, k] = (a0 + da * frac[k]) * tone + sd_range[i] * z
                nc += z * cos_wt[k]
                ns += z * sin_wt[k]
            c, s_ = c * cd - s_ * sd_step, s_ * cd + c * sd_step
        if not keep:
            nc, ns = _noise_sums_at(1.0, gram_chol, sums_noise[i, 4, 0], sums_noise[i, 4, 1])
        total_var = 0.0
        uc_sum = us_sum = 0.0
        for q in range(4):
            total_var += var_q[i, q]
            u[q, 0], u[q, 1] = _noise_sums_at(np.sqrt(var_q[i, q]), gram_chol, sums_noise[i, q, 0], sums_noise[i, q, 1])
            uc_sum += u[q, 0]
            us_sum += u[q, 1]
        for q in range(4):
            noise_c, noise_s = u[q, 0], u[q, 1]
            if not single:
                share = var_q[i, q] / total_var if total_var > 0 else 0.0
                noise_c += share * (sd_range[i] * nc - uc_sum)
                noise_s += share * (sd_range[i] * ns - us_sum)
            da_q = amp_a[i, 1, q] - amp_a[i, 0, q]
            acc_c = amp_a[i, 0, q] * tc + da_q * fc + noise_c
            acc_s = amp_a[i, 0, q] * ts + da_q * fs + noise_s
            zq[i, q] = complex(2.0 / n * acc_s, 2.0 / n * acc_c)
        if single:
            acc_c = a0 * tc + da * fc + sd_range[i] * nc
            acc_s = a0 * ts + da * fs + sd_range[i] * ns
            zr[i] = complex(2.0 / n * acc_s, 2.0 / n * acc_c)
        else:
            zr[i] = zq[i, 0] + zq[i, 1] + zq[i, 2] + zq[i, 3]
