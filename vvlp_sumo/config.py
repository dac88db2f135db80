"""Typed run configuration, the two presets and TOML loading with validation.

A :class:`Config` has one section per part of the physics (``tx``, ``qrx``, ``noise``,
``weather``, ``daylight``, ``timing``). Every field carries its unit in its name and, in its
metadata, the accepted range or choices and the source of its default value.

Presets:

``physics`` (default)
    The survey's model done right (docs/spec/PHYSICS.md, docs/physics.md).
``survey2023``
    Reproduces the survey's published simulator, deviations included
    (docs/spec/SURVEY_PRESET.md). Every deviation is one named field below.

Users override fields from TOML (``[section] field = value``, optionally ``preset = "..."`` at
the top) or from Python with :meth:`Config.replace`. Unknown keys, wrong types and out-of-range
values raise :class:`~vvlp_sumo.errors.ConfigError` naming the key and what is accepted.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any, Mapping

try:  # Python >= 3.11
    import tomllib
except ModuleNotFoundError:  # pragma: no cover - Python 3.10
    import tomli as tomllib

from .constants import SPEED_OF_LIGHT_AIR_SURVEY_M_PER_S, SPEED_OF_LIGHT_VACUUM_M_PER_S
from .errors import ConfigError

WEATHERS = ("clear", "rain", "fog")
DAYLIGHTS = ("night", "indirect_sun", "direct_sun")
PRESETS = ("physics", "survey2023")

_INF = math.inf


def _num(
    default: float, lo: float = -_INF, hi: float = _INF, *, lo_open: bool = False, unit: str = "", source: str = ""
) -> Any:
    """A float field with a closed (or left-open) range [lo, hi]."""
    return field(
        default=default,
        metadata={"kind": float, "lo": lo, "hi": hi, "lo_open": lo_open, "unit": unit, "source": source},
    )


def _int(default: int, lo: int, hi: int, *, source: str = "") -> Any:
    return field(
        default=default, metadata={"kind": int, "lo": lo, "hi": hi, "lo_open": False, "unit": "", "source": source}
    )


def _choice(default: str, choices: tuple[str, ...], *, source: str = "") -> Any:
    return field(default=default, metadata={"kind": str, "choices": choices, "source": source})


def _schedule(choices: tuple[str, ...], *, source: str = "") -> Any:
    """A condition changing over simulated time: "T1:name, T2:name, ..." (SUMO time [s],
    increasing; from T on, that condition; before the first T, the section's ``condition``)."""
    return field(default="", metadata={"kind": "schedule", "choices": choices, "source": source})


def parse_schedule(text: str, choices: tuple[str, ...], key: str = "schedule") -> list[tuple[float, str]]:
    """[(from_s, name), ...] of a schedule string; a one-line ConfigError naming ``key``."""
    out: list[tuple[float, str]] = []
    for item in (p.strip() for p in text.split(",")):
        if not item:
            continue
        t_text, sep, name = item.partition(":")
        try:
            t = float(t_text)
        except ValueError:
            t = math.nan
        if not sep or not math.isfinite(t) or t < 0 or name.strip() not in choices:
            raise ConfigError(f"{key}: entry {item!r}: expected TIME_S:NAME with NAME one of {', '.join(choices)}")
        if out and t <= out[-1][0]:
            raise ConfigError(f"{key}: entry {item!r}: times must increase")
        out.append((t, name.strip()))
    return out


def condition_at(schedule: str, choices: tuple[str, ...], default: str, t_s: float) -> str:
    """The condition a schedule string gives at SUMO time ``t_s`` (``default`` before its first
    entry, or without a schedule)."""
    current = default
    for start, name in parse_schedule(schedule, choices) if schedule else ():
        if t_s + 1e-9 >= start:
            current = name
    return current


def _text(default: str, *, source: str = "") -> Any:
    return field(default=default, metadata={"kind": "path", "source": source})


def _names(default: str, *, source: str = "") -> Any:
    """A comma-separated list of names (free text: the scenario's own, e.g. SUMO polygon types)."""
    return field(default=default, metadata={"kind": "names", "source": source})


@dataclass(frozen=True)
class TxConfig:
    """Transmitter (LED head/tail light)."""

    power_w: float = _num(
        2.0, 0.0, lo_open=True, unit="W", source="paper Table 'Simulator Setup Parameters': tail light 2 W"
    )
    pattern: str = _choice(
        "lambertian", ("lambertian", "tabulated", "asymmetric_example"), source="PHYSICS.md section 2"
    )
    half_power_angle_deg: float = _num(
        20.0, 0.0, 89.0, lo_open=True, unit="deg", source="paper: 20 deg Lambertian tail light (also 35, 50)"
    )
    #: How the Lambertian order m = -ln 2 / ln cos(Phi) is used: exactly ("exact", PHYSICS.md),
    #: or truncated to an integer as the survey's simulator did ("truncate", SURVEY_PRESET.md 3).
    lambertian_order_rounding: str = _choice("exact", ("exact", "truncate"), source="PHYSICS.md 2 / SURVEY_PRESET.md 3")
    #: Tabulated pattern file (CSV or NPZ, docs/physics.md "Tabulated TX patterns"); used when
    #: pattern = "tabulated".
    pattern_file: str = _text("")
    tone_frequency_hz: float = _num(1.0e6, 0.0, lo_open=True, unit="Hz", source="paper Table: pure tone, 1 MHz")


@dataclass(frozen=True)
class QrxConfig:
    """Quadrant-photodiode receiver (QRX) behind a plano-convex lens."""

    responsivity_a_per_w: float = _num(0.5, 0.0, lo_open=True, unit="A/W", source="paper Table: gamma_i = 0.5 A/W")
    aperture_area_m2: float = _num(
        31.2e-6, 0.0, lo_open=True, unit="m^2", source="paper Table: 6.3 mm diameter aperture stop, 31.2 mm^2"
    )
    #: "solid_angle": P = I(phi) A cos(psi) / d^2 (PHYSICS.md 2); "survey_planar_corners": the
    #: survey simulator's planar-angle corner approximation without incidence cosine
    #: (SURVEY_PRESET.md 3).
    power_model: str = _choice(
        "solid_angle", ("solid_angle", "survey_planar_corners"), source="PHYSICS.md 2 / SURVEY_PRESET.md 3"
    )
    detector_side_m: float = _num(
        6.3e-3, 0.0, lo_open=True, unit="m", source="paper Table: d_H = 6.3 mm (used by the planar model)"
    )
    #: QRX response table: "plano_convex_survey2023" (shipped) or a path to a CSV file with
    #: columns angle_deg, imbalance.
    response_table: str = _text("plano_convex_survey2023", source="SURVEY_PRESET.md: ray-traced table of the survey")
    #: Interpolation of the response table: monotone cubic ("pchip") or linear (survey).
    response_interpolation: str = _choice("pchip", ("pchip", "linear"), source="PHYSICS.md 3 / SURVEY_PRESET.md 6")
    usable_fov_deg: float = _num(
        53.0, 0.0, 89.0, lo_open=True, unit="deg", source="PHYSICS.md 3: the table saturates at |theta| >= 54 deg"
    )
    #: The lens's field of view: links inside it deliver power, so a range, and a bearing where
    #: they are also inside the usable FoV above; beyond it no light reaches the detector.
    lens_fov_deg: float = _num(
        60.0, 0.0, 89.0, lo_open=True, unit="deg", source="PHYSICS.md 3 / paper: FoV about +-60 deg"
    )
    max_range_m: float = _num(50.0, 0.0, lo_open=True, unit="m", source="ours: links beyond this are not evaluated")


@dataclass(frozen=True)
class NoiseConfig:
    """Receiver noise, paper Eq. (5) with the parameter table's values."""

    #: "psd": sigma^2 of Eq. (5) in the effective band, treated as a one-sided PSD
    #: N0 = sigma^2 / B_eff, per-sample variance N0 f_s / 2 (PHYSICS.md 4).
    #: "survey_per_sample": the survey simulator's per-sample variance K_P P + K_0
    #: (SURVEY_PRESET.md 7).
    model: str = _choice("psd", ("psd", "survey_per_sample"), source="PHYSICS.md 4 / SURVEY_PRESET.md 7")
    effective_bandwidth_hz: float = _num(
        100.0e3, 0.0, lo_open=True, unit="Hz", source="paper Table note b: 100 kHz band-pass"
    )
    transconductance_s: float = _num(30e-3, 0.0, lo_open=True, unit="S", source="paper Table: g = 30 mS")
    #: Input capacitance of each quadrant's front end. We apply the full table value to each
    #: quadrant channel (conservative; the table gives one front end's C).
    capacitance_f: float = _num(45e-12, 0.0, unit="F", source="paper Table: C = 45 pF")
    feedback_resistance_ohm: float = _num(2840.0, 0.0, lo_open=True, unit="Ohm", source="paper Table: R = 2.84 kOhm")
    channel_noise_factor: float = _num(1.5, 0.0, unit="1", source="paper Table: Gamma = 1.5")
    i_b2: float = _num(0.562, 0.0, unit="1", source="paper Table: I_B2 = 0.562")
    i_b3: float = _num(0.0868, 0.0, unit="1", source="paper Table: I_B3 = 0.0868")
    temperature_k: float = _num(298.0, 0.0, lo_open=True, unit="K", source="paper Table: 298 K")
    adc_rate_hz: float = _num(10.0e6, 0.0, lo_open=True, unit="Hz", source="paper Section IV: 10 MSPS ADCs")
    #: Scale of the signal shot-noise term (1 = Eq. 5; the survey's ES1 DFT used 0.01).
    signal_shot_scale: float = _num(1.0, 0.0, 1.0, unit="1", source="SURVEY_PRESET.md, ES1 note")


@dataclass(frozen=True)
class WeatherConfig:
    """Weather attenuation 10^(-a d / 10) with a in dB/m (paper Table, ref. fograin)."""

    condition: str = _choice("clear", WEATHERS)
    clear_db_per_m: float = _num(0.0, 0.0, 10.0, unit="dB/m", source="paper Table: clear")
    rain_db_per_m: float = _num(0.1, 0.0, 10.0, unit="dB/m", source="paper Table: heavy rain (~10 mm/h) 0.1 dB/m")
    fog_db_per_m: float = _num(0.3, 0.0, 10.0, unit="dB/m", source="paper Table: dense fog (~200 m) 0.3 dB/m")
    #: Weather changing over SUMO time, e.g. "600:rain, 1200:fog" (SUMO runs; docs/availability.md)
    schedule: str = _schedule(WEATHERS, source="ours")

    def at(self, t_s: float) -> str:
        """The weather at SUMO time ``t_s`` (``schedule``, else ``condition``)."""
        return condition_at(self.schedule, WEATHERS, self.condition, t_s)

    def attenuation_db_per_m(self, condition: str | None = None) -> float:
        return float(getattr(self, f"{check_choice('weather', condition or self.condition, WEATHERS)}_db_per_m"))


@dataclass(frozen=True)
class DaylightConfig:
    """Background (ambient light) photocurrent per receiver channel (paper Table, Moreira)."""

    condition: str = _choice("night", DAYLIGHTS)
    night_background_a: float = _num(10e-6, 0.0, 1.0, unit="A", source="paper Table: night-time 10 uA")
    indirect_sun_background_a: float = _num(750e-6, 0.0, 1.0, unit="A", source="paper Table: day, indirect sun 750 uA")
    direct_sun_background_a: float = _num(
        5100e-6, 0.0, 1.0, unit="A", source="paper text (ES5) via PHYSICS.md 4: 5100 uA"
    )
    #: Daylight changing over SUMO time, e.g. "0:night, 1800:indirect_sun" (SUMO runs)
    schedule: str = _schedule(DAYLIGHTS, source="ours")

    def at(self, t_s: float) -> str:
        """The daylight at SUMO time ``t_s`` (``schedule``, else ``condition``)."""
        return condition_at(self.schedule, DAYLIGHTS, self.condition, t_s)

    def background_a(self, condition: str | None = None) -> float:
        return float(getattr(self, f"{check_choice('daylight', condition or self.condition, DAYLIGHTS)}_background_a"))


LIGHTS_DAYTIME = ("front", "none")


@dataclass(frozen=True)
class LightsConfig:
    """Which vehicle lights are on (survey Section V-B: head/tail lights are not always on by
    day). At night every equipped vehicle's lights are on. By day (``daylight.condition`` not
    ``night``) a share ``day_on_share`` of the vehicles drive with head and tail lights on (drawn
    per vehicle id and seed); the others show only their daytime running lights: the front
    lights (``daytime_running_lights = "front"``, as EU cars since 2011) or none. A vehicle's
    ``<param key="vlp.lights" value="on|off|front|rear"/>`` overrides the policy."""

    day_on_share: float = _num(
        1.0, 0.0, 1.0, unit="1", source="ours: 1 = the survey's evaluations, where every light is on"
    )
    daytime_running_lights: str = _choice(
        "front", LIGHTS_DAYTIME, source="EU Directive 2008/89/EC: daytime running lights at the front"
    )
    #: a parked vehicle (SUMO's parking stop, off the lane): "off" takes no part in VLP (neither
    #: sends nor receives, no relation; still an occluder), "on" keeps its lights and receivers
    parked: str = _choice("off", ("off", "on"), source="ours: a parked car's lights are off")


@dataclass(frozen=True)
class ObstaclesConfig:
    """Static obstacles to the line of sight (:mod:`vvlp_sumo.obstacles`): the SUMO polygons
    (``<poly>`` of the scenario's additional files) of these types block the links that cross
    their outlines. Comma-separated; a type matches itself and its subtypes (``building`` also
    ``building.yes``); "" for none."""

    polygon_types: str = _names("building", source="ours: polyconvert's OSM type of a building's footprint")


@dataclass(frozen=True)
class TimingConfig:
    """Estimation rate, measurement window and propagation conventions."""

    vlp_rate_hz: float = _num(
        100.0, 0.0, 10_000.0, lo_open=True, unit="Hz", source="paper Section IV: 100 Hz positioning rate"
    )
    #: "period": the measurement window is the whole estimation period (PHYSICS.md 5);
    #: "fixed": a window of window_s seconds (survey: 1 ms, SURVEY_PRESET.md 1).
    window_mode: str = _choice("period", ("period", "fixed"), source="PHYSICS.md 5 / SURVEY_PRESET.md 1")
    window_s: float = _num(
        1e-3, 0.0, 1.0, lo_open=True, unit="s", source="SURVEY_PRESET.md 1: 10 000 samples at 10 MSPS"
    )
    #: "continuous": amplitude and delay vary across the window; "frozen_at_start": the channel
    #: is frozen at the first sample of the interval (SURVEY_PRESET.md 1).
    channel_update: str = _choice(
        "continuous", ("continuous", "frozen_at_start"), source="PHYSICS.md 4 / SURVEY_PRESET.md 1"
    )
    speed_of_light_m_per_s: float = _num(
        SPEED_OF_LIGHT_VACUUM_M_PER_S, 1e8, 4e8, unit="m/s", source="SI exact value; survey used 299 702 547 (air)"
    )
    #: Delay from the 3-D distance ("3d", Eq. 4 with PHYSICS.md 2) or from the horizontal
    #: distance only ("horizontal", SURVEY_PRESET.md 5).
    delay_geometry: str = _choice("3d", ("3d", "horizontal"), source="PHYSICS.md 2 / SURVEY_PRESET.md 5")

    def period_s(self) -> float:
        """Estimation period T = 1 / vlp_rate [s]."""
        return 1.0 / self.vlp_rate_hz

    def window_length_s(self) -> float:
        """Measurement window length [s]."""
        return self.period_s() if self.window_mode == "period" else self.window_s

    def channel_frozen(self) -> bool:
        """Whether the channel is held at the window's start over the window (survey2023,
        SURVEY_PRESET.md 1) instead of varying to its end."""
        return self.channel_update == "frozen_at_start"


@dataclass(frozen=True)
class MeasureConfig:
    """Measurement techniques (survey Table II) and their fidelity (PHYSICS.md 4)."""

    #: "analytic": draw lock-in outputs from their sampling distribution (fast, default);
    #: "waveform": sample the quadrant currents at the ADC rate and run the DSP.
    #: "bound": no noise and no estimators: links in view, predicted stds, CRLBs and the
    #: mobility error only (fleet studies; docs/availability.md).
    fidelity: str = _choice("analytic", ("analytic", "waveform", "bound"), source="PHYSICS.md 4")
    #: Which VLP instants the bound fidelity evaluates in a SUMO run: "sampled" (the last one of
    #: each SUMO step, the instant availability samples; a running fix's bound needs only the
    #: displacement over one period, taken from the truth) or "every" instant.
    bound_instants: str = _choice("sampled", ("sampled", "every"), source="ours (docs/availability.md)")
    #: With "sampled": the interval [s] between the sampled instants (the last instant of the
    #: SUMO step that reaches each multiple of it; a multiple of the step length); 0: every
    #: SUMO step. A coarser sample costs the plugin, the relations and the join in proportion.
    bound_sample_interval_s: float = _num(0.0, 0.0, 3600.0, unit="s", source="ours (docs/availability.md)")
    #: Lock-in reference for the per-quadrant amplitudes: "estimated" (phase of the summed
    #: signal) or "genie" (the true delay; SURVEY_PRESET.md 8).
    bearing_reference: str = _choice("estimated", ("estimated", "genie"), source="PHYSICS.md 4 / SURVEY_PRESET.md 8")
    #: Phase of the DFT range: "ml" (angle of the averaged product) or "mean_of_angles"
    #: (mean of per-sample angles; SURVEY_PRESET.md 9).
    phase_estimator: str = _choice("ml", ("ml", "mean_of_angles"), source="PHYSICS.md 4 / SURVEY_PRESET.md 9")
    #: Range input: the sum of the four quadrant signals, or one front-end channel carrying the
    #: whole link power (the survey's ES1 set-up, SURVEY_PRESET.md 10).
    range_input: str = _choice("quadrant_sum", ("quadrant_sum", "single_channel"))
    #: Minimum post-integration SNR (|amplitude| / noise sigma per component, squared) for a
    #: detection. 13 dB: a Rayleigh false-alarm probability exp(-10^1.3 / 2) ~ 5e-5 per link.
    detection_snr_db: float = _num(13.0, -20.0, 60.0, unit="dB", source="ours (see docstring)")
    #: Smallest lock-in output of either half of a QRX (Q_A + Q_B, Q_C + Q_D, each Q the
    #: magnitude of the mean of the output voltage times the reference, i.e. half the quadrant's
    #: tone amplitude times R_F) for a bearing; below it the bearing is BELOW_THRESHOLD. 0: no
    #: such threshold (physics: detection_snr_db decides); the survey's simulator: 1e-5 V.
    bearing_min_lockin_v: float = _num(0.0, 0.0, 1.0, unit="V", source="SURVEY_PRESET.md 8: 1e-5 V")
    autodigital_r: int = _int(5000, 1, 10**7, source="paper ES1: r = 5000 (Bechadergue)")
    autodigital_n: int = _int(4, 1, 1000, source="paper ES1: N = 4")
    autodigital_clock_hz: float = _num(100e6, 0.0, 1e12, lo_open=True, unit="Hz", source="paper ES1: f_clock = 100 MHz")
    #: Comparator-input noise of the auto-digital receiver at the flip-flop sampling instants:
    #: "bandlimited" (the band-pass output: correlated over ~1/B_eff) or "white_per_sample"
    #: (independent per sample with the per-sample variance; SURVEY_PRESET.md 10).
    autodigital_noise: str = _choice(
        "bandlimited", ("bandlimited", "white_per_sample"), source="PHYSICS.md 4 / SURVEY_PRESET.md 10"
    )
    #: Master clock of a discrete-time simulation of the auto-digital circuit [Hz]; with one, the
    #: D flip-flop registers its input one master tick after each clock edge (an edge is seen at
    #: the first tick where the clock is high). 0: continuous time, samples on the edges.
    autodigital_master_clock_hz: float = _num(
        0.0, 0.0, 1e15, unit="Hz", source="ours / SURVEY_PRESET.md 10 (10 GHz; see docs/validation.md)"
    )


@dataclass(frozen=True)
class PositioningConfig:
    """Position estimation conventions (PHYSICS.md 5-6, SURVEY_PRESET.md 1 and 11)."""

    #: Truth an estimate is compared with: at the window's end, when the estimate becomes
    #: available ("window_end", PHYSICS.md 5), or at the middle of the estimation interval
    #: ("interval_middle", the survey's sample 10 i + 5, SURVEY_PRESET.md 1).
    error_reference: str = _choice(
        "window_end", ("window_end", "interval_middle"), source="PHYSICS.md 5 / SURVEY_PRESET.md 1"
    )
    #: A recorded pair (ES5's tracks) in the ego's receiver frame: the rigid transform of each
    #: instant (translation to the ego's RX 1, rotation by its heading: "rigid"), or the survey's
    #: conversion, the world-frame differences of the light positions as receiver-frame
    #: coordinates without the ego's yaw ("survey_world_axes": the world axes turned by the
    #: multiple of 90 deg nearest the ego's first heading; docs/validation.md, ES5).
    recorded_pair_frame: str = _choice(
        "rigid", ("rigid", "survey_world_axes"), source="ours / the survey's ES5 (docs/validation.md)"
    )
    #: Running fixes: alpha_v measured from +x as the formulas expect ("from_x"), or the survey's
    #: angle from +y fed to them ("survey_from_y", SURVEY_PRESET.md 11).
    running_fix_angle: str = _choice("from_x", ("from_x", "survey_from_y"), source="PHYSICS.md 6 / SURVEY_PRESET.md 11")
    #: Displacement between the actual measurement instants ("measurement_instants") or between
    #: the ends of the two intervals ("survey_interval_ends", SURVEY_PRESET.md 11).
    running_fix_displacement: str = _choice(
        "measurement_instants",
        ("measurement_instants", "survey_interval_ends"),
        source="PHYSICS.md 6 / SURVEY_PRESET.md 11",
    )
    #: Running fixes at every estimate ("every") or on odd estimate indices only ("odd", survey).
    running_fix_every: str = _choice("every", ("every", "odd"), source="SURVEY_PRESET.md 11")
    #: Running range fix's root: of the two circle intersections the one in front with the larger
    #: y, NaN where the circles do not meet ("larger_y"), or the survey's: cos(psi) clipped to
    #: [-1, 1] and always the '+' root ("survey_plus_clipped", SURVEY_PRESET.md 11).
    running_range_root: str = _choice(
        "larger_y", ("larger_y", "survey_plus_clipped"), source="PHYSICS.md 6 / SURVEY_PRESET.md 11"
    )
    #: Reported displacement noise: the survey's text writes N(0, 0.83 mm^2) and N(0, 0.02 deg^2),
    #: read here as variances (std 0.911 mm, 0.1414 deg); its code uses them as stds (survey2023).
    displacement_std_m: float = _num(0.000911, 0.0, 1.0, unit="m", source="survey text: N(0, 0.83 mm^2), a variance")
    heading_std_deg: float = _num(0.1414, 0.0, 90.0, unit="deg", source="survey text: N(0, 0.02 deg^2), a variance")


SECTIONS: dict[str, type] = {
    "tx": TxConfig,
    "qrx": QrxConfig,
    "noise": NoiseConfig,
    "weather": WeatherConfig,
    "daylight": DaylightConfig,
    "timing": TimingConfig,
    "measure": MeasureConfig,
    "positioning": PositioningConfig,
    "lights": LightsConfig,
    "obstacles": ObstaclesConfig,
}


@dataclass(frozen=True)
class Config:
    """The whole resolved configuration of a run."""

    preset: str = "physics"
    tx: TxConfig = field(default_factory=TxConfig)
    qrx: QrxConfig = field(default_factory=QrxConfig)
    noise: NoiseConfig = field(default_factory=NoiseConfig)
    weather: WeatherConfig = field(default_factory=WeatherConfig)
    daylight: DaylightConfig = field(default_factory=DaylightConfig)
    timing: TimingConfig = field(default_factory=TimingConfig)
    measure: MeasureConfig = field(default_factory=MeasureConfig)
    positioning: PositioningConfig = field(default_factory=PositioningConfig)
    lights: LightsConfig = field(default_factory=LightsConfig)
    obstacles: ObstaclesConfig = field(default_factory=ObstaclesConfig)

    def replace(self, overrides: Mapping[str, Any], origin: str = "override") -> "Config":
        """A copy with ``{"section": {"field": value}}`` or ``{"section.field": value}`` applied.

        Every key and value is validated; ``origin`` (a file name, "--set") prefixes messages.
        """
        nested: dict[str, dict[str, Any]] = {}
        for key, value in overrides.items():
            if "." in key:
                section, name = key.split(".", 1)
                nested.setdefault(section, {})[name] = value
            elif isinstance(value, Mapping):
                nested.setdefault(key, {}).update(value)
            else:
                raise ConfigError(
                    f"{origin}: unknown key '{key}'; expected a section ({', '.join(SECTIONS)}) or 'preset'"
                )
        new = {}
        for section, values in nested.items():
            if section not in SECTIONS:
                raise ConfigError(f"{origin}: unknown section '{section}'; expected one of {', '.join(SECTIONS)}")
            current = getattr(self, section)
            known = {f.name: f for f in fields(current)}
            changes = {}
            for name, value in values.items():
                if name not in known:
                    raise ConfigError(f"{origin}: unknown key '{section}.{name}'; expected one of {', '.join(known)}")
                changes[name] = _validate(f"{section}.{name}", known[name], value, origin)
            new[section] = dataclasses.replace(current, **changes)
        return dataclasses.replace(self, **new)

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


def check_choice(what: str, value: str, choices: tuple[str, ...]) -> str:
    """Return ``value`` if it is one of ``choices``, else raise a one-line ConfigError."""
    if value not in choices:
        raise ConfigError(f"unknown {what} '{value}'; expected one of {', '.join(choices)}")
    return value


def _validate(key: str, f: dataclasses.Field, value: Any, origin: str) -> Any:
    meta = f.metadata
    kind = meta.get("kind")
    where = f"{origin}: {key}"
    if kind is float or kind is int:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(
                f"{where} = {value!r}: expected a number{' in ' + meta.get('unit') if meta.get('unit') else ''}"
            )
        if kind is int and not float(value).is_integer():
            raise ConfigError(f"{where} = {value!r}: expected a whole number")
        value = kind(value)
        lo, hi, lo_open = meta["lo"], meta["hi"], meta["lo_open"]
        if not math.isfinite(value) or value < lo or value > hi or (lo_open and value == lo):
            rng = f"{'(' if lo_open else '['}{lo:g}, {hi:g}]"
            raise ConfigError(
                f"{where} = {value!r} is out of range; expected {rng}{' ' + meta['unit'] if meta.get('unit') else ''}"
            )
        return value
    if kind is str:
        if not isinstance(value, str) or value not in meta["choices"]:
            raise ConfigError(f"{where} = {value!r}: expected one of {', '.join(meta['choices'])}")
        return value
    if kind == "schedule":
        if not isinstance(value, str):
            raise ConfigError(f"{where} = {value!r}: expected a string TIME_S:NAME, ...")
        parse_schedule(value, meta["choices"], where)
        return value
    if kind == "path":
        if not isinstance(value, str):
            raise ConfigError(f"{where} = {value!r}: expected a string (file name)")
        return value
    if kind == "names":
        if not isinstance(value, str):
            raise ConfigError(f"{where} = {value!r}: expected a string of comma-separated names")
        return value
    raise AssertionError(f"field {key} has no validation kind")  # programming error


def preset(name: str = "physics") -> Config:
    """The named preset (``physics`` or ``survey2023``)."""
    check_choice("preset", name, PRESETS)
    if name == "physics":
        return Config()
    # survey2023: every value below is a fact about the survey's published simulator,
    # documented item by item in docs/spec/SURVEY_PRESET.md.
    return Config(preset="survey2023").replace(
        {
            "tx.lambertian_order_rounding": "truncate",  # item 3: m = int(-ln2/ln cos)
            "qrx.power_model": "survey_planar_corners",  # item 3
            "qrx.response_interpolation": "linear",  # item 6
            "qrx.lens_fov_deg": 53.0,  # no link beyond the usable FoV (as this preset was verified)
            "noise.model": "survey_per_sample",  # item 7
            "weather.rain_db_per_m": 0.05,  # item 4 (table says 0.1)
            "weather.fog_db_per_m": 0.2,  # item 4 (table says 0.3)
            "daylight.night_background_a": 51e-6,  # item 7 (table says 10 uA)
            "daylight.indirect_sun_background_a": 739.5e-6,  # item 7 (table says 750 uA)
            "daylight.direct_sun_background_a": 5100e-6,  # item 7
            "timing.window_mode": "fixed",  # item 1: 1 ms window
            "timing.window_s": 1e-3,
            "timing.channel_update": "frozen_at_start",  # item 1
            "timing.speed_of_light_m_per_s": SPEED_OF_LIGHT_AIR_SURVEY_M_PER_S,  # item 5
            "timing.delay_geometry": "horizontal",  # item 5
            "measure.bearing_reference": "genie",  # item 8
            "measure.phase_estimator": "mean_of_angles",  # item 9
            "measure.bearing_min_lockin_v": 1e-5,  # item 8: no bearing below 1e-5 V
            "measure.autodigital_noise": "white_per_sample",  # item 10
            "measure.autodigital_master_clock_hz": 10e9,  # item 10 (the one-tick latency is ours)
            "positioning.error_reference": "interval_middle",  # item 1
            "positioning.recorded_pair_frame": "survey_world_axes",  # ES5: no rotation by the ego's yaw
            "positioning.running_fix_angle": "survey_from_y",  # item 11
            "positioning.running_fix_displacement": "survey_interval_ends",  # item 11
            "positioning.running_fix_every": "odd",  # item 11
            "positioning.running_range_root": "survey_plus_clipped",  # item 11
            "positioning.displacement_std_m": 0.00083,  # item 11: the code's std 0.83 mm
            "positioning.heading_std_deg": 0.02,  # item 11: the code's std 0.02 deg
        },
        origin="survey2023 preset",
    )


def load_toml(path: str | Path, preset_name: str | None = None) -> Config:
    """Load a TOML configuration file on top of its preset.

    The preset is ``preset_name`` if given, else the file's top-level ``preset`` key, else
    ``physics``.
    """
    path = Path(path)
    try:
        with path.open("rb") as fh:
            data = tomllib.load(fh)
    except FileNotFoundError:
        raise ConfigError(f"{path}: no such configuration file") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path}: not valid TOML ({exc})") from None
    file_preset = data.pop("preset", None)
    if file_preset is not None and not isinstance(file_preset, str):
        raise ConfigError(f"{path}: preset = {file_preset!r}: expected one of {', '.join(PRESETS)}")
    name = preset_name or file_preset or "physics"
    if name not in PRESETS:
        raise ConfigError(f"{path}: preset = '{name}': expected one of {', '.join(PRESETS)}")
    return preset(name).replace(data, origin=str(path))


def resolve(
    preset_name: str | None = None,
    config_file: str | Path | None = None,
    overrides: Mapping[str, Any] | None = None,
    origin: str = "command line",
) -> Config:
    """Preset, then the TOML file, then explicit overrides (CLI flags, or a study file's keys:
    ``origin`` names where they came from in errors), in that order."""
    cfg = load_toml(config_file, preset_name) if config_file else preset(preset_name or "physics")
    return cfg.replace(overrides, origin=origin) if overrides else cfg


def to_toml(cfg: Config) -> str:
    """The resolved configuration as TOML text (loadable again with :func:`load_toml`)."""
    lines = [
        "# Sources in the comments: 'paper' is the survey (Soner et al.); PHYSICS.md and",
        "# SURVEY_PRESET.md (with their section / item numbers) are docs/spec/ of vvlp-sumo.",
        f'preset = "{cfg.preset}"',
    ]
    for section in SECTIONS:
        lines.append(f"\n[{section}]")
        obj = getattr(cfg, section)
        for f in fields(obj):
            value = getattr(obj, f.name)
            if isinstance(value, str):
                text = f'"{value}"'
            elif isinstance(value, int):
                text = str(value)
            else:
                text = repr(float(value))
            meta = f.metadata
            note = " ".join(x for x in (f"[{meta['unit']}]" if meta.get("unit") else "", meta.get("source", "")) if x)
            lines.append(f"{f.name} = {text}" + (f"  # {note}" if note else ""))
    return "\n".join(lines) + "\n"
