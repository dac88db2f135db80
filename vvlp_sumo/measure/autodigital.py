"""Auto-digital direct range (Bechadergue et al.; survey Section III-A-1, Fig. "rangemeas" a).

The received tone passes a zero-crossing comparator; a D flip-flop clocked at
f_h = f_e r / (r + 1) heterodynes it (and the ego's own transmitted tone) down to the
intermediate frequency f_i = f_e / (r + 1); the XOR of the two IF square waves is high for the
IF time shift twice per IF period, and a counter at f_clock counts high ticks over N XOR pulses
(N/2 IF periods). Range: d = c * count * f_i / (2 N f_clock f_e) (SURVEY_PRESET.md 10).

Because the flip-flop samples the comparator once per f_h period, edges move in whole flip-flop
samples: the output lattice is q_s = c / (2 N f_e r) (7.49 mm for r = 5000, N = 4, 1 MHz), and a
whole-sample shift on every pulse is c / (2 f_e r) = 2.997 cm.

Comparator input at the flip-flop instants t_k: a sin(2 pi f_e t_k + psi0 - phi) + n_k, with
a the link's tone amplitude and phi the round-trip phase (see :mod:`.signals`); the TX side has
the same psi0 = -pi/32 (the survey's comparator phase offset, which keeps samples off the exact
zero crossings of a tone on the lattice; it cancels in the XOR). The flip-flop instants are
t_k = k / f_h, or with a master clock of a discrete-time simulation (``survey2023``: 10 GHz)
one master tick later, t_k = k / f_h + 1 / f_master (an edge-triggered flip-flop sees the edge
at the first tick where its clock is high; our reading of SURVEY_PRESET.md 10, docs/validation.md).
Noise n_k:

* ``bandlimited`` (physics): the 100 kHz band-pass output, n = n_c cos(w t) - n_s sin(w t) with
  n_c, n_s first-order Gauss-Markov processes (correlation exp(-2 B_eff dt), total variance
  N0 B_eff); edges jitter but do not chatter.
* ``white_per_sample`` (survey): independent per sample with the per-sample variance; near each
  crossing the comparator chatters and the count averages over it.

Fidelities: ``waveform`` simulates the flip-flop samples (N r / 2 per measurement, 10^4 for
the defaults), the XOR and the counter exactly; ``analytic`` draws the count from its
first-order distribution (the noise-free quantised count plus a Gaussian whole-sample
perturbation with the model's variance).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.signal import lfilter
from scipy.special import ndtr

from ..config import Config
from ..reasons import Reason
from .signals import LinkSignals

#: Comparator phase offset of TX and RX tones [rad] (SURVEY_PRESET.md 10: -pi/32).
COMPARATOR_PHASE_OFFSET_RAD = -np.pi / 32


@dataclass(frozen=True)
class AutoDigitalParams:
    tone_frequency_hz: float
    r: int
    n_pulses: int
    clock_hz: float
    speed_of_light_m_per_s: float
    master_clock_hz: float = 0.0

    @classmethod
    def from_config(cls, cfg: Config) -> "AutoDigitalParams":
        m = cfg.measure
        return cls(
            cfg.tx.tone_frequency_hz,
            m.autodigital_r,
            m.autodigital_n,
            m.autodigital_clock_hz,
            cfg.timing.speed_of_light_m_per_s,
            m.autodigital_master_clock_hz,
        )

    @property
    def sample_delay_s(self) -> float:
        """Flip-flop sampling instants after the clock edges: one master tick, or 0 [s]."""
        return 1.0 / self.master_clock_hz if self.master_clock_hz > 0 else 0.0

    @property
    def sampling_phase_rad(self) -> float:
        """Tone phase at the flip-flop instants, common to TX and RX: comparator offset plus the
        tone's advance over the sampling delay [rad]."""
        return COMPARATOR_PHASE_OFFSET_RAD + 2 * np.pi * self.tone_frequency_hz * self.sample_delay_s

    @property
    def flipflop_hz(self) -> float:
        return self.tone_frequency_hz * self.r / (self.r + 1)

    @property
    def intermediate_hz(self) -> float:
        return self.tone_frequency_hz / (self.r + 1)

    @property
    def n_samples(self) -> int:
        """Flip-flop samples in the gate of N XOR pulses = N/2 IF periods of r samples each."""
        return int(round(self.n_pulses * self.r / 2))

    @property
    def gate_s(self) -> float:
        return self.n_samples / self.flipflop_hz

    @property
    def sample_lattice_m(self) -> float:
        """Range change for one whole flip-flop sample on one pulse, c / (2 N f_e r) [m]."""
        return self.speed_of_light_m_per_s / (2 * self.n_pulses * self.tone_frequency_hz * self.r)

    def count_to_range_m(self, count: np.ndarray) -> np.ndarray:
        """d = c count f_i / (2 N f_clock f_e) (SURVEY_PRESET.md 10)."""
        return (
            self.speed_of_light_m_per_s
            * count
            * self.intermediate_hz
            / (2 * self.n_pulses * self.clock_hz * self.tone_frequency_hz)
        )


def _noise_sigma_a(sig: LinkSignals, cfg: Config) -> np.ndarray:
    """Comparator-input noise sigma of the auto-digital front end (one channel, whole link)."""
    if cfg.measure.autodigital_noise == "white_per_sample":
        return np.sqrt(sig.single_noise_var_per_sample_a2)
    n0 = 2 * sig.single_noise_var_per_sample_a2 / sig.adc_rate_hz  # PSD of that front end
    return np.sqrt(n0 * cfg.noise.effective_bandwidth_hz)


def _edge_fraction(p: AutoDigitalParams) -> float:
    """Fractional flip-flop position of the TX comparator crossings (rising and falling)."""
    x = -p.sampling_phase_rad * p.r / (2 * np.pi)
    return x - np.floor(x)


def predicted_std_m(sig: LinkSignals, cfg: Config) -> np.ndarray:
    """First-order std of the auto-digital range [m].

    Per RX edge, the count varies by V whole samples^2: ``white_per_sample`` - the sum over
    samples near the crossing of p(1-p), p = Phi(-a |sin(2 pi u / r)| / sigma); ``bandlimited`` -
    the edge jitter (sigma r / (2 pi a))^2 plus 1/12 for its quantisation. N RX edges per gate.
    """
    p = AutoDigitalParams.from_config(cfg)
    a = sig.amplitude_total_a
    sigma = _noise_sigma_a(sig, cfg)
    with np.errstate(divide="ignore", invalid="ignore"):
        s = sigma * p.r / (2 * np.pi * a)  # edge jitter in samples (small-noise)
    if cfg.measure.autodigital_noise == "white_per_sample":
        f = _edge_fraction(p)
        j = np.arange(-64, 65)
        u = np.abs(j + f)  # offsets of the samples around the crossing [samples]
        with np.errstate(divide="ignore", invalid="ignore"):
            pk = ndtr(-(a[:, None] * np.abs(np.sin(2 * np.pi * u / p.r))) / sigma[:, None])
        v_discrete = np.sum(pk * (1 - pk), axis=-1)
        v = np.where(s < 16, v_discrete, s / np.sqrt(np.pi))  # continuum: s * int Phi(1-Phi)
    else:
        v = s**2 + 1 / 12
    return p.sample_lattice_m * np.sqrt(p.n_pulses * v)


def autodigital_range(
    sig: LinkSignals, cfg: Config, rng: np.random.Generator, fidelity: str | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(range_m, predicted_std_m, reason) of the auto-digital technique for every link."""
    fidelity = fidelity or cfg.measure.fidelity
    p = AutoDigitalParams.from_config(cfg)
    std = predicted_std_m(sig, cfg)
    if fidelity == "waveform":
        d = _simulate(sig, cfg, p, rng)
    else:
        shift = 4 * np.pi * p.tone_frequency_hz * sig.delay_s.mean(axis=1) * p.r / (2 * np.pi)
        f = _edge_fraction(p)
        width = np.ceil(f + shift) - np.ceil(f)  # noise-free pulse width [samples]
        var = (std / p.sample_lattice_m) ** 2
        extra = np.round(rng.standard_normal(width.shape) * np.sqrt(np.where(np.isfinite(var), var, 0)))
        d = p.sample_lattice_m * (p.n_pulses * width + extra)
    ok = sig.reason == Reason.OK
    return np.where(ok, d, np.nan), np.where(ok, std, np.nan), sig.reason.copy()


def _simulate(sig: LinkSignals, cfg: Config, p: AutoDigitalParams, rng: np.random.Generator) -> np.ndarray:
    """Event-level simulation at the flip-flop instants: comparator, XOR, counter."""
    n_links, k_total = sig.amplitude_a.shape[0], p.n_samples
    k = np.arange(k_total)
    t = k / p.flipflop_hz + p.sample_delay_s
    # TX tone phase at the flip-flop instants: 2 pi f_e k / f_h = 2 pi k (r+1)/r = 2 pi (k mod r)/r
    tx_phase = 2 * np.pi * (k % p.r) / p.r + p.sampling_phase_rad
    tx_bit = np.sin(tx_phase) >= 0
    ticks = np.diff(np.floor(np.arange(k_total + 1) * (p.clock_hz / p.flipflop_hz)))
    a = sig.amplitude_total_a
    sigma = _noise_sigma_a(sig, cfg)
    w = 2 * np.pi * p.tone_frequency_hz
    out = np.empty(n_links)
    chunk = max(1, 2_000_000 // k_total)
    for lo in range(0, n_links, chunk):
        s = slice(lo, min(lo + chunk, n_links))
        tau0, tau1 = sig.delay_s[s, 0], sig.delay_s[s, 1]
        phi = 2 * w * (tau0[:, None] + (tau1 - tau0)[:, None] * (t / p.gate_s))
        rx = a[s, None] * np.sin(tx_phase - phi)
        shape = rx.shape
        if cfg.measure.autodigital_noise == "white_per_sample":
            noise = rng.standard_normal(shape) * sigma[s, None]
        else:
            rho = np.exp(-2 * cfg.noise.effective_bandwidth_hz / p.flipflop_hz)
            drive = np.sqrt(1 - rho**2) * sigma[s, None]
            nc, ns = (lfilter([1.0], [1.0, -rho], rng.standard_normal(shape), axis=-1) * drive for _ in range(2))
            # start both in their stationary distribution
            nc += (rng.standard_normal((shape[0], 1)) * sigma[s, None]) * rho ** (k + 1)
            ns += (rng.standard_normal((shape[0], 1)) * sigma[s, None]) * rho ** (k + 1)
            noise = nc * np.cos(w * t) - ns * np.sin(w * t)
        rx_bit = (rx + noise) >= 0
        out[s] = p.count_to_range_m((rx_bit ^ tx_bit) @ ticks)
    return out
