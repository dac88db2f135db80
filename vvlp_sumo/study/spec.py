"""Study files: a base scenario and axes, expanded into runs (docs/studies.md).

A study file is TOML::

    [study]
    scenario = "highway"          # a shipped scenario or a .sumocfg (relative to this file)
    begin_s = 60.0                # SUMO alone until then (warm-up)
    duration_s = 10.0             # simulated seconds with VLP per run
    methods = "hybrid,fused"
    preset = "physics"

    [config]                      # the base configuration's overrides, as in a config file
    qrx.max_range_m = 50.0

    [grid]                        # every combination of these values
    penetration = [0.5, 1.0]
    daylight = ["night", "indirect_sun"]

    [random]                      # and/or random samples, each combined with every grid point
    samples = 4
    seed = 7                      # of the sampling itself
    day_on_share = { uniform = [0.0, 1.0] }
    weather = { choice = ["clear", "rain", "fog"] }

Axes (in ``[grid]`` and ``[random]``): ``scenario``, ``seed``, ``penetration``, ``demand`` (SUMO
``--scale``), ``weather``, ``daylight``, ``day_on_share`` (``lights.day_on_share``),
``fidelity`` (``measure.fidelity``), ``methods``, or any configuration key ``section.field``;
for VLP in the loop (docs/control.md) ``control`` (the followers' controller: a run drives its
platoon only with it), ``source``, ``source_latency_s``, ``outage``, ``leader``, ``link`` and
``blackout``, as the options of ``vvlp-sumo run``.

Each run is a pure function of its :class:`RunSpec` (configuration, scenario, seed...): its id
is a hash of that content (and of the scenario file's bytes), so a study re-run finds the runs
it has finished by id, whatever order or executor produced them.
"""

from __future__ import annotations

import functools
import hashlib
import itertools
import json
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..config import resolve
from ..errors import VvlpError

try:  # Python >= 3.11
    import tomllib
except ModuleNotFoundError:  # pragma: no cover - Python 3.10
    import tomli as tomllib

#: the control loop's arguments (``vvlp_sumo.control.loop.build_loop``) and their defaults
CONTROL_KEYS = {
    "source": "truth", "source_latency_s": 0.0, "outage": "coast", "leader": None, "blackout": None, "link": "",
}  # fmt: skip
#: axis name -> configuration key it sets (None: a run argument, not configuration)
AXES = {
    "scenario": None,
    "seed": None,
    "penetration": None,
    "demand": None,
    "methods": None,
    "weather": "weather.condition",
    "daylight": "daylight.condition",
    "day_on_share": "lights.day_on_share",
    "fidelity": "measure.fidelity",
    **{name: None for name in ("control", *CONTROL_KEYS)},
}
STUDY_KEYS = (
    "scenario", "begin_s", "duration_s", "methods", "preset", "seed", "penetration", "demand", "warnings",
    "control", *CONTROL_KEYS,
)  # fmt: skip


@dataclass(frozen=True)
class RunSpec:
    """Everything one run depends on (its id hashes this and every input file's bytes)."""

    scenario: str  # resolved .sumocfg path
    begin_s: float
    duration_s: float
    seed: int
    penetration: float
    demand: float | None  # SUMO --scale (None: the scenario's demand)
    methods: str
    preset: str
    overrides: dict = field(default_factory=dict)  # configuration key "section.field" -> value
    axes: dict = field(default_factory=dict)  # the axis values that made this run (for the tables)
    #: collision-warning thresholds (docs/warnings.md), None: no warnings table
    warnings: str | None = None
    #: a controlled run's loop (docs/control.md): ``control`` and :data:`CONTROL_KEYS`; None:
    #: SUMO drives every vehicle
    control: dict | None = None

    def config(self):
        return resolve(self.preset, None, self.overrides)

    def control_loop(self):
        """The run's control loop (:func:`vvlp_sumo.control.loop.build_loop`; None: SUMO drives
        every vehicle)."""
        if self.control is None:
            return None
        from ..control.loop import build_loop
        from ..positioning import get_methods

        c = self.control
        return build_loop(
            c["control"], [m.name for m in get_methods(self.methods)], self.seed, source=c["source"],
            latency_s=c["source_latency_s"], outage=c["outage"], leader=c["leader"], blackout=c["blackout"],
            link=c["link"],
        )  # fmt: skip

    @functools.cached_property
    def run_id(self) -> str:
        """A hash of the run's content: its parameters, the resolved configuration (and the
        bytes of a pattern file it names) and every input file of the scenario
        (:func:`vvlp_sumo.cosim.scenarios.inputs_digest`: the .sumocfg, its network, routes,
        additionals, a state to load, the files they include, a replay's files), not their
        spelling or location. Computed once per spec, when the study is expanded (a spec sent
        to a worker carries it)."""
        from ..cosim.scenarios import file_digest, inputs_digest

        content = asdict(self)
        content.pop("axes")
        if content["warnings"] is None:  # (run ids of studies without warnings as before)
            content.pop("warnings")
        if content["control"] is None:  # (nor of runs without a control loop)
            content.pop("control")
        cfg = self.config()
        content["config"] = cfg.to_dict()  # the resolved physics, not its spelling
        if cfg.tx.pattern_file:
            content["pattern_file_sha256"] = file_digest(Path(cfg.tx.pattern_file))
        content["inputs"] = inputs_digest(self.scenario)
        content["scenario"] = Path(self.scenario).name
        text = json.dumps(content, sort_keys=True, default=str)
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def columns(self) -> dict[str, Any]:
        """The run's parameters as table columns (docs/studies.md)."""
        cfg = self.config()
        control = {} if self.control is None else {
            "control": self.control["control"],
            "source": self.control["source"],
            "source_latency_s": float(self.control["source_latency_s"]),
            "outage": self.control["outage"],
        }  # fmt: skip
        return control | {
            "scenario": Path(self.scenario).stem,
            "seed": self.seed,
            "penetration": self.penetration,
            "demand": float("nan") if self.demand is None else self.demand,
            "weather": cfg.weather.condition,
            "daylight": cfg.daylight.condition,
            "day_on_share": cfg.lights.day_on_share,
            "fidelity": cfg.measure.fidelity,
            "preset": self.preset,
        }


@dataclass(frozen=True)
class Study:
    path: Path
    name: str
    runs: list[RunSpec]


def _where(path: Path, key: str) -> str:
    return f"{path}: {key}"


def load_study(path: str | Path) -> Study:
    """Read and validate a study file; every run's configuration is resolved here, so a bad
    value fails before any run starts (one line naming the file and key)."""
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise VvlpError(f"{path}: no such study file") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise VvlpError(f"{path}: not valid TOML ({exc})") from None
    unknown = set(data) - {"study", "config", "grid", "random"}
    if unknown:
        raise VvlpError(f"{path}: unknown table [{sorted(unknown)[0]}]; expected [study], [config], [grid], [random]")
    study = data.get("study", {})
    for key in study:
        if key not in STUDY_KEYS:
            raise VvlpError(f"{_where(path, 'study.' + key)}: unknown key; expected one of {', '.join(STUDY_KEYS)}")
    if "scenario" not in study and "scenario" not in data.get("grid", {}):
        raise VvlpError(f"{path}: study.scenario is missing (a shipped scenario name or a .sumocfg path)")
    base = {
        "scenario": study.get("scenario"),
        "begin_s": _number(path, "study.begin_s", study.get("begin_s", 0.0), 0.0),
        "duration_s": _number(path, "study.duration_s", study.get("duration_s", 20.0), 0.0, lo_open=True),
        "methods": study.get("methods", "all"),
        "preset": study.get("preset", "physics"),
        "seed": study.get("seed", 0),
        "penetration": study.get("penetration", 1.0),
        "demand": study.get("demand"),
        "warnings": _warnings(path, study.get("warnings")),
        "control": study.get("control"),
        **{key: study.get(key, default) for key, default in CONTROL_KEYS.items()},
    }
    overrides = _flatten(data.get("config", {}))
    grid = data.get("grid", {})
    points = _grid_points(path, grid)
    samples = _random_points(path, data.get("random", {}))
    runs = []
    for g in points:
        for r in samples:
            axes = {**g, **r}
            runs.append(_run_spec(path, base, overrides, axes))
    ids = [r.run_id for r in runs]
    if len(set(ids)) != len(ids):
        dup = next(i for i in ids if ids.count(i) > 1)
        raise VvlpError(f"{path}: two runs with identical content (id {dup}); remove the repeated axis value")
    return Study(path, path.stem, runs)


def _flatten(table: dict, prefix: str = "") -> dict:
    out = {}
    for key, value in table.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(_flatten(value, name + "."))
        else:
            out[name] = value
    return out


def _number(path, key, value, lo, lo_open=False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise VvlpError(f"{_where(path, key)} = {value!r}: expected a number")
    if value < lo or (lo_open and value == lo):
        raise VvlpError(f"{_where(path, key)} = {value!r}: expected {'>' if lo_open else '>='} {lo:g}")
    return float(value)


def _check_axis(path, table: str, name: str) -> None:
    if name not in AXES and "." not in name:
        raise VvlpError(
            f"{_where(path, table + '.' + name)}: unknown axis; expected one of {', '.join(AXES)} or section.field"
        )


def _grid_points(path, grid: dict) -> list[dict]:
    names, values = [], []
    for name, vals in grid.items():
        _check_axis(path, "grid", name)
        if not isinstance(vals, list) or not vals:
            raise VvlpError(f"{_where(path, 'grid.' + name)} = {vals!r}: expected a non-empty list of values")
        names.append(name)
        values.append(vals)
    return [dict(zip(names, combo)) for combo in itertools.product(*values)]


def _random_points(path, table: dict) -> list[dict]:
    table = dict(table)
    if not table:
        return [{}]
    samples = table.pop("samples", None)
    if isinstance(samples, bool) or not isinstance(samples, int) or samples < 1:
        raise VvlpError(f"{_where(path, 'random.samples')} = {samples!r}: expected a whole number >= 1")
    seed = table.pop("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise VvlpError(f"{_where(path, 'random.seed')} = {seed!r}: expected a whole number >= 0")
    rng = np.random.default_rng(seed)
    draws: dict[str, list] = {}
    for name, dist in table.items():
        _check_axis(path, "random", name)
        key = _where(path, "random." + name)
        if not isinstance(dist, dict) or len(dist) != 1 or next(iter(dist)) not in ("uniform", "choice"):
            raise VvlpError(f"{key} = {dist!r}: expected {{ uniform = [lo, hi] }} or {{ choice = [...] }}")
        kind, arg = next(iter(dist.items()))
        if not isinstance(arg, list) or not arg:
            raise VvlpError(f"{key}.{kind} = {arg!r}: expected a non-empty list")
        if kind == "uniform":
            if len(arg) != 2 or not all(isinstance(a, (int, float)) and not isinstance(a, bool) for a in arg):
                raise VvlpError(f"{key}.uniform = {arg!r}: expected [lo, hi]")
            draws[name] = [float(v) for v in rng.uniform(arg[0], arg[1], samples)]
        else:
            draws[name] = [arg[i] for i in rng.integers(0, len(arg), samples)]
    return [{name: draws[name][i] for name in draws} for i in range(samples)]


def _run_spec(path: Path, base: dict, overrides: dict, axes: dict) -> RunSpec:
    from ..cosim.scenarios import resolve_scenario
    from ..positioning import get_methods

    args = dict(base)
    cfg_over = dict(overrides)
    for name, value in axes.items():
        key = AXES.get(name, name)
        if key is None:
            args[name] = value
        else:
            cfg_over[key] = value
    scenario = args["scenario"]
    if not isinstance(scenario, str):
        raise VvlpError(f"{path}: scenario = {scenario!r}: expected a scenario name or a .sumocfg path")
    if scenario.endswith(".sumocfg") and not Path(scenario).is_absolute():
        scenario = str((path.parent / scenario).resolve())
    try:
        sumocfg = resolve_scenario(scenario)
        get_methods(args["methods"])
        spec = RunSpec(
            scenario=str(Path(sumocfg).resolve()),
            begin_s=float(args["begin_s"]),
            duration_s=float(args["duration_s"]),
            seed=_whole(path, "seed", args["seed"]),
            penetration=_share(path, "penetration", args["penetration"]),
            demand=None if args["demand"] is None else _number(path, "demand", args["demand"], 0.0, lo_open=True),
            methods=str(args["methods"]),
            preset=str(args["preset"]),
            overrides=cfg_over,
            axes=dict(axes),
            warnings=args["warnings"],
            control=_control(path, args),
        )
        cfg = resolve(spec.preset, None, spec.overrides, origin=str(path))  # every override checked, named by its key
        spec.control_loop()  # the control options checked as `run` checks them
        if spec.warnings and cfg.measure.fidelity == "bound":
            raise VvlpError(f"{_where(path, 'study.warnings')}: the bound fidelity has no fixes to warn from")
    except VvlpError as exc:  # ConfigError included; the scenario and methods lookups do not know the file
        raise VvlpError(str(exc) if str(exc).startswith(f"{path}: ") else f"{path}: {exc}") from None
    return spec


def _control(path, args: dict) -> dict | None:
    """A run's control-loop arguments (None without ``control``), their types checked (their
    values by :meth:`RunSpec.control_loop`): one line naming the study file and the option."""
    given = [k for k, default in CONTROL_KEYS.items() if args[k] != default]
    if args["control"] is None:
        if given:
            raise VvlpError(f"{_where(path, given[0])}: needs control (the followers' controller, e.g. 'acc:h=1.2')")
        return None
    control = {"control": args["control"], **{k: args[k] for k in CONTROL_KEYS}}
    for key, value in control.items():
        want = (int, float) if key == "source_latency_s" else str
        if value is not None and (isinstance(value, bool) or not isinstance(value, want)):
            expected = "a string" if want is str else "a number"
            raise VvlpError(f"{_where(path, key)} = {value!r}: expected {expected}")
    control["source_latency_s"] = float(control["source_latency_s"])
    return control


def _warnings(path, value) -> str | None:
    """The thresholds of ``study.warnings`` (a string as ``run --warnings``; true: the defaults)."""
    from ..safety.episodes import DEFAULT_THRESHOLDS, parse_thresholds

    if value is None or value is False:
        return None
    spec = DEFAULT_THRESHOLDS if value is True else value
    if not isinstance(spec, str):
        raise VvlpError(f'{_where(path, "study.warnings")} = {value!r}: expected true or thresholds such as "ttc<3.0"')
    parse_thresholds(spec, _where(path, "study.warnings ="))
    return spec


def _whole(path, key, value) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise VvlpError(f"{_where(path, key)} = {value!r}: expected a whole number >= 0")
    return int(value)


def _share(path, key, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0.0 <= value <= 1.0:
        raise VvlpError(f"{_where(path, key)} = {value!r}: expected a share in [0, 1]")
    return float(value)
