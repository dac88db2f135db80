"""The ``vvlp-sumo`` command.

Every user error (bad name, bad file, bad value) is reported as one line
``vvlp-sumo: error: ...`` with exit code 2; no traceback.
"""

from __future__ import annotations

import argparse
import signal
import sys
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from . import __version__
from .allocator import keep_freed_memory
from .config import DAYLIGHTS, PRESETS, WEATHERS, check_choice, resolve, to_toml, tomllib
from .errors import VvlpError, interrupted
from .paper import EXPERIMENTS


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (no usage dump)."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {message} (see --help)\n")


def _parse_set(items: Sequence[str]) -> dict[str, Any]:
    """``--set section.key=value`` pairs; values are TOML literals, else plain strings."""
    out: dict[str, Any] = {}
    for item in items:
        key, sep, text = item.partition("=")
        if not sep or "." not in key:
            raise VvlpError(f"--set {item!r}: expected section.key=value, e.g. tx.power_w=1.5")
        try:
            out[key.strip()] = tomllib.loads(f"v = {text.strip()}")["v"]
        except tomllib.TOMLDecodeError:
            out[key.strip()] = text.strip()
    return out


def _add_config_args(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--preset", default=None, metavar="NAME", help=f"configuration preset: {', '.join(PRESETS)} (default physics)"
    )
    p.add_argument(
        "--config",
        default=None,
        metavar="FILE.toml",
        help="TOML file overriding preset fields (see docs/configuration.md)",
    )
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="SECTION.KEY=VALUE",
        help="override one configuration field (repeatable)",
    )


def _config_from(args: argparse.Namespace):
    if args.preset is not None:
        check_choice("preset", args.preset, PRESETS)
    return resolve(args.preset, args.config, _parse_set(args.set))


def _names(text: str, choices: tuple[str, ...], what: str) -> list[str]:
    if text == "all":
        return list(choices)
    return [check_choice(what, name.strip(), choices) for name in text.split(",")]


def _floats(text: str, n_min: int, n_max: int, what: str, sep: str = ",") -> list[float]:
    try:
        values = [float(v) for v in text.split(sep)]
    except ValueError:
        values = []
    if not n_min <= len(values) <= n_max or not all(np.isfinite(values)):
        raise VvlpError(
            f"{what} {text!r}: expected {n_min}{'-' + str(n_max) if n_max > n_min else ''} numbers separated by '{sep}'"
        )
    return values


def _cmd_channel(args: argparse.Namespace) -> int:
    from .report.link_budget import link_budget_table

    cfg = _config_from(args)
    weathers = _names(args.weather, WEATHERS, "weather")
    daylights = _names(args.daylight, DAYLIGHTS, "daylight")
    if args.tx is not None:
        xyz = _floats(args.tx, 2, 3, "--tx")
        points = np.array([xyz + [0.0] * (3 - len(xyz))])
    else:
        start, stop, step = _floats(args.range, 3, 3, "--range", sep=":")
        if not (0 < start <= stop and step > 0):
            raise VvlpError(f"--range {args.range!r}: expected START:STOP:STEP with 0 < START <= STOP, STEP > 0")
        y = np.arange(start, stop + step * 1e-9, step)
        points = np.stack([np.zeros_like(y), y, np.zeros_like(y)], axis=-1)
    table = link_budget_table(cfg, points, weathers, daylights)
    import pandas as pd

    with pd.option_context("display.max_rows", None, "display.width", 200, "display.float_format", "{:.4g}".format):
        print(
            f"# link budget, preset {cfg.preset}; TX in the receiver-face frame "
            f"(x lateral, y along the face normal, z up), P in uW, sigma in nA"
        )
        print(table.to_string(index=False))
    if args.csv:
        try:
            table.to_csv(args.csv, index=False)
        except OSError as exc:
            raise VvlpError(f"--csv {args.csv}: cannot write ({exc.strerror or exc})") from None
        print(f"wrote {args.csv}")
    if args.plot:
        from .report.channel_plot import plot_channel

        try:
            plot_channel(table, args.plot, title=f"Link budget ({cfg.preset} preset)")
        except OSError as exc:
            raise VvlpError(f"--plot {args.plot}: cannot write ({exc.strerror or exc})") from None
        print(f"wrote {args.plot}")
    return 0


#: the paper command's experiment inputs (each experiment says which it takes)
PAPER_INPUTS = ("tracks", "ego", "target", "start_ms", "end_ms", "trajectory", "pattern")


def _cmd_paper(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from .paper import get_experiment

    exp = get_experiment(args.scenario)
    if args.iterations is None:
        args.iterations = exp.default_iterations
    if args.iterations < 2:
        raise VvlpError(f"--iterations {args.iterations}: expected at least 2 (a std needs two)")
    cfg = _config_from(args)
    inputs = {k: getattr(args, k) for k in PAPER_INPUTS if getattr(args, k) is not None}
    stray = sorted(set(inputs) - set(exp.inputs))
    if stray:
        raise VvlpError(
            f"--{stray[0].replace('_', '-')} is not an input of {exp.name} (it takes: "
            f"{', '.join('--' + k.replace('_', '-') for k in exp.inputs) or 'none'})"
        )
    if any(k not in inputs for k in exp.requires):
        raise VvlpError(exp.needs)
    # the bar shows after 1 s: bad inputs found while loading stay a one-line error
    with tqdm(total=exp.steps(cfg), desc=exp.name.upper(), unit=exp.unit, disable=args.quiet, delay=1.0) as bar:
        table = exp.run(cfg, args.iterations, args.seed, bar.update, **inputs)
    paths = exp.write(args.out, table)
    print(exp.summary(table, cfg, args.iterations))
    for p in paths:
        print(f"wrote {p}")
    return 0


def _cmd_build_most(args: argparse.Namespace) -> int:
    from .cosim.most import build_most

    classes = tuple(c.strip() for c in args.classes.split(",")) if args.classes else None
    say = (lambda msg: None) if args.quiet else (lambda msg: print(msg, file=sys.stderr))
    files = build_most(args.source, args.out, args.end, args.seed, args.state_at, classes, progress=say)
    for role, path in files.items():
        print(f"  {role:18s} {path}")
    run_cfg = files.get("sumocfg_from_state", files["sumocfg"])
    print(f"  run it:            vvlp-sumo run {run_cfg} --duration 10 --out RUN")
    return 0


def _cmd_scenarios(args: argparse.Namespace) -> int:
    from .cosim.scenarios import SCENARIOS, routes_dir

    for name, text in SCENARIOS.items():
        print(f"{name:14s} {text}")
    print(f"(files: {routes_dir()}; any .sumocfg path works too)")
    return 0


#: ``run --duration`` when not given, for scenarios that are not replays [s]
DEFAULT_DURATION_S = 20.0
#: the run options' command-line flags (their one-line errors name these)
RUN_FLAGS = {
    "penetration": "--penetration",
    "duration_s": "--duration",
    "chunk_rows": "--chunk-rows",
    "begin_s": "--begin",
}


def _cmd_run(args: argparse.Namespace) -> int:
    from .cosim.replay import replay_path
    from .cosim.run_options import check_run_options
    from .cosim.runner import SumoRun
    from .cosim.scenarios import config_end_s, resolve_scenario
    from .positioning import get_methods

    if args.vlp_rate is not None and not args.vlp_rate > 0:
        raise VvlpError(f"--vlp-rate {args.vlp_rate:g}: expected a positive rate in Hz")
    overrides = _parse_set(args.set)
    for key, value in (
        ("timing.vlp_rate_hz", args.vlp_rate),
        ("weather.condition", args.weather),
        ("daylight.condition", args.daylight),
        ("measure.fidelity", args.fidelity),
    ):
        if value is not None:
            overrides[key] = value
    if args.preset is not None:
        check_choice("preset", args.preset, PRESETS)
    cfg = resolve(args.preset, args.config, overrides)
    methods = get_methods(args.methods)
    sumocfg = resolve_scenario(args.scenario)
    control = _control_loop(args, methods)
    duration = args.duration
    if duration is None and control is not None:  # a controlled scenario's whole span
        end_s = config_end_s(sumocfg)
        duration = end_s - (args.begin or 0.0) if end_s else DEFAULT_DURATION_S
    if duration is None and not replay_path(Path(sumocfg)).is_file():
        duration = DEFAULT_DURATION_S  # a replay's default is its recorded span (SumoRun)
    sumo_args = ["--scale", str(args.demand_scale)] if args.demand_scale is not None else []
    if args.sumo_args:
        import shlex

        try:
            sumo_args += shlex.split(args.sumo_args)
        except ValueError as exc:
            raise VvlpError(f"--sumo-args {args.sumo_args!r}: {exc}") from None
    if args.warm_cache is not None:  # SUMO alone up to --begin once per key, its state loaded after
        from .cosim.warm_start import warm_state

        if not (args.begin or 0.0) > 0:
            raise VvlpError("--warm-cache needs --begin S > 0 (the warm-up it saves)")
        state, made = warm_state(sumocfg, args.seed, tuple(sumo_args), args.begin, args.warm_cache)
        print(f"warm start: {'saved' if made else 'loaded'} {state}", file=sys.stderr)
        sumo_args += ["--load-state", str(state)]
    gui = None
    if args.gui:
        import os

        from .cosim.gui import GuiOptions, parse_speed

        if not os.environ.get("DISPLAY"):
            raise VvlpError("--gui needs a display (DISPLAY is not set); run without --gui")
        gui = GuiOptions(speed=parse_speed(args.gui_speed), quit_at_end=args.gui_quit, ego=args.gui_ego)
    elif args.gui_ego or args.gui_quit or args.gui_speed != "1":
        raise VvlpError("--gui-speed, --gui-ego and --gui-quit need --gui")
    check_run_options(args.penetration, duration, args.chunk_rows, args.begin, RUN_FLAGS)
    if args.warnings is not None:  # bad thresholds or a run without fixes: an error before the run
        from .safety.episodes import DEFAULT_THRESHOLDS, parse_thresholds

        args.warnings = args.warnings or DEFAULT_THRESHOLDS
        parse_thresholds(args.warnings, "--warnings")
        if cfg.measure.fidelity == "bound":
            raise VvlpError("--warnings needs fixes: the bound fidelity has none; use --fidelity analytic")
    run = SumoRun(
        sumocfg,
        cfg,
        methods,
        seed=args.seed,
        penetration=args.penetration,
        duration_s=duration,
        out_dir=args.out,
        sumo_args=tuple(sumo_args),
        gui=gui,
        manifest_extra={
            "command": "run",
            "scenario": args.scenario,
            "warnings": args.warnings,
            "control": control.options if control else None,
        },
        begin_s=args.begin,
        overwrite=args.overwrite,
        chunk_rows=args.chunk_rows,
        measurements=args.measurements,
        availability=args.availability or args.warnings is not None,  # the warnings' truth: relations
        control=control,
    )
    return _run_with_progress(run, run.duration_s or 0.0, Path(sumocfg).stem, args.quiet, args.out)


def _run_with_progress(run, total_s: float, name: str, quiet: bool, out) -> int:
    """Run to the end with a progress bar, then write and print the report; 130 on Ctrl-C."""
    status = "complete"
    try:
        # the run's folder exists already: enter the run before anything slow (imports), so that
        # a Ctrl-C from here on ends its manifest as interrupted
        with run:
            from tqdm import tqdm

            with tqdm(
                total=total_s,
                unit="sim-s",
                desc=name,
                disable=quiet,
                bar_format="{l_bar}{bar}| {n:.1f}/{total_fmt} sim-s [{elapsed}<{remaining}, {rate_fmt}]",
            ) as bar:
                run.run(progress=bar.update)
    except Exception as exc:  # a Ctrl-C that a library re-raised as its own error, else a failure
        if not interrupted(exc):
            raise
        status = "interrupted"
    except KeyboardInterrupt:
        status = "interrupted"
    from .report.run_report import write_report

    text, paths = write_report(out)
    print(text, end="")
    tables = [f"{t}/ parquet parts" for t in ("estimates", "links", "relations") if (Path(out) / t).is_dir()]
    print(f"wrote {out} ({'; '.join([', '.join(p.name for p in paths)] + tables + ['manifest.json'])})")
    if status == "interrupted":
        print(f"interrupted: finished parts are kept; continue with: vvlp-sumo resume {out}", file=sys.stderr)
    return 130 if status == "interrupted" else 0


def _cmd_resume(args: argparse.Namespace) -> int:
    from .cosim.runner import SumoRun

    run = SumoRun.resume(args.dir)
    print(
        f"resuming {args.dir} after t = {run.replay_until_s:.2f} s"
        if run.replay_until_s is not None
        else f"resuming {args.dir} from the start (no estimates were written)",
        file=sys.stderr,
    )
    return _run_with_progress(run, run.duration_s or 0.0, Path(run.sumocfg).stem, args.quiet, args.dir)


def _cmd_study_run(args: argparse.Namespace) -> int:
    from .report.study_report import write_study_report
    from .study.driver import run_study

    if args.address and args.executor != "ray":
        raise VvlpError("--address needs --executor ray")
    study, results = run_study(args.study, args.out, args.executor, args.processes, args.address, args.quiet)
    text, paths = write_study_report(args.out)
    print(text, end="")
    tables = "availability*.parquet, outages.parquet" + (
        ", warnings.parquet" if (Path(args.out) / "warnings.parquet").is_file() else ""
    )
    print(f"wrote {args.out} ({', '.join(p.name for p in paths)}; {tables}, runs.csv)")
    failed = [r for r in results if r["status"] != "complete"]
    return 1 if failed else 0


def _cmd_study_report(args: argparse.Namespace) -> int:
    from .report.study_report import write_study_report

    text, paths = write_study_report(args.dir, args.method)
    print(text, end="")
    print(f"wrote {', '.join(str(p) for p in paths)}")
    return 0


def _cmd_report(args: argparse.Namespace) -> int:
    from .report.run_report import write_report

    text, paths = write_report(args.dir)
    print(text, end="")
    print(f"wrote {', '.join(str(p) for p in paths)}")
    return 0


def _cmd_warnings(args: argparse.Namespace) -> int:
    from .recorder import read_run
    from .report.warnings_report import write_warnings_report
    from .safety.episodes import DEFAULT_THRESHOLDS, parse_thresholds

    spec = args.thresholds or read_run(args.dir).manifest.get("warnings") or DEFAULT_THRESHOLDS
    text, paths = write_warnings_report(args.dir, parse_thresholds(spec), args.latency)
    print(text, end="")
    print(f"wrote {', '.join(str(p) for p in paths)}")
    return 0


def _cmd_config_show(args: argparse.Namespace) -> int:
    print(to_toml(_config_from(args)), end="")
    return 0


def build_parser(argv: Sequence[str] | None = None) -> argparse.ArgumentParser:
    """The command line's parser; the commands other packages add (:func:`_add_installed_commands`)
    are looked up unless ``argv`` names one of vvlp-sumo's own (the lookup reads every installed
    distribution's metadata: ~0.4 s with a few hundred)."""
    parser = _Parser(
        prog="vvlp-sumo", description="Vehicular visible light positioning (VLP) co-simulation for Eclipse SUMO."
    )
    parser.add_argument("--version", action="version", version=f"vvlp-sumo {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    _add_channel(sub)
    _add_paper(sub)
    _add_scenario_commands(sub)
    _add_run_commands(sub)
    _add_warnings_command(sub)
    _add_study(sub)
    _add_config(sub)
    command = next((a for a in argv if not a.startswith("-")), None) if argv is not None else None
    if command not in sub.choices:
        _add_installed_commands(sub)
    return parser


def _add_channel(sub) -> None:
    """The sub-parser(s) of the channel command."""
    ch = sub.add_parser(
        "channel", help="link budget (power per quadrant, noise, SNR, delay) for one TX position or a range sweep"
    )
    ch.add_argument("--tx", metavar="X,Y[,Z]", help="TX position [m] in the receiver-face frame")
    ch.add_argument(
        "--range",
        default="1:20:1",
        metavar="START:STOP:STEP",
        help="on-axis range sweep [m] when --tx is not given (default 1:20:1)",
    )
    ch.add_argument("--weather", default="all", metavar="W[,W]", help=f"{', '.join(WEATHERS)} or all (default all)")
    ch.add_argument("--daylight", default="all", metavar="D[,D]", help=f"{', '.join(DAYLIGHTS)} or all (default all)")
    ch.add_argument("--plot", metavar="FILE.png", help="draw power and SNR versus distance")
    ch.add_argument("--csv", metavar="FILE.csv", help="also write the table as CSV")
    _add_config_args(ch)
    ch.set_defaults(func=_cmd_channel)


def _add_paper(sub) -> None:
    """The sub-parser(s) of the paper command."""
    pp = sub.add_parser("paper", help="reproduce one of the survey's evaluation scenarios")
    pp.add_argument(
        "scenario",
        choices=list(EXPERIMENTS),
        metavar="SCENARIO",
        help=", ".join(f"{k} ({v})" for k, v in EXPERIMENTS.items()),
    )
    pp.add_argument("--out", required=True, metavar="DIR", help="output folder (CSV, PNG)")
    pp.add_argument(
        "--iterations",
        type=int,
        default=None,
        help="Monte-Carlo iterations (default: the survey's; es1 100, es2 1000, es3 1000, es4 50, es5 500, "
        "es6 500, es7 2000)",
    )
    pp.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    pp.add_argument("--tracks", metavar="FILE.csv", help="es5: INTERACTION track file of the collision threat")
    pp.add_argument("--ego", metavar="ID", help="es5: the following (ego) vehicle's track id")
    pp.add_argument("--target", metavar="ID", help="es5: the leading (target) vehicle's track id")
    pp.add_argument(
        "--start-ms",
        type=int,
        metavar="T",
        help="es5: first timestamp_ms of the threat (default: the pair's first frame)",
    )
    pp.add_argument(
        "--end-ms", type=int, metavar="T", help="es5: last timestamp_ms of the threat (default: 1.5 s after its start)"
    )
    pp.add_argument(
        "--trajectory", metavar="FILE.npz", help="es6, es7: relative trajectory (survey format; default: our platoon)"
    )
    pp.add_argument("--pattern", metavar="FILE", help="es7: a measured TX pattern (CSV/NPZ, docs/physics.md)")
    pp.add_argument("--quiet", action="store_true", help="no progress bar")
    _add_config_args(pp)
    pp.set_defaults(func=_cmd_paper)


def _add_scenario_commands(sub) -> None:
    """The sub-parser(s) of build-most and scenarios."""
    bm = sub.add_parser(
        "build-most",
        help="build the MoST (Monaco) city scenario from a MoST folder with SUMO's tools (docs/real_networks.md)",
    )
    bm.add_argument("source", metavar="MOST_DIR", help="a folder like MoST's: network.osm, most.netcfg, typemap/, ...")
    bm.add_argument("--out", required=True, metavar="DIR", help="folder for the network, demand and .sumocfg")
    bm.add_argument("--end", type=float, default=2400.0, metavar="S", help="last departure [s] (default 2400)")
    bm.add_argument("--seed", type=int, default=0, help="random seed of the demand (default 0)")
    bm.add_argument(
        "--state-at", type=float, default=None, metavar="S", help="also save SUMO's state at S s (a warm start)"
    )
    bm.add_argument(
        "--classes",
        default=None,
        metavar="C[,C]",
        help="demand classes (default all: passenger, motorcycle, truck, bus, bicycle, pedestrian)",
    )
    bm.add_argument("--quiet", action="store_true", help="no progress messages")
    bm.set_defaults(func=_cmd_build_most)

    sc = sub.add_parser("scenarios", help="list the shipped SUMO scenarios")
    sc.set_defaults(func=_cmd_scenarios)


def _add_run_commands(sub) -> None:
    """The sub-parser(s) of run, resume and report."""
    rn = sub.add_parser("run", help="run a SUMO scenario with VLP for every pair of equipped vehicles in view")
    rn.add_argument(
        "scenario", metavar="SCENARIO|FILE.sumocfg", help="a shipped scenario (see 'scenarios') or a .sumocfg"
    )
    rn.add_argument(
        "--out", required=True, metavar="DIR", help="output folder (parquet parts, manifest, summary, figures)"
    )
    rn.add_argument(
        "--duration",
        type=float,
        default=None,
        help="simulated seconds with VLP (default 20; a replay: to its last recorded sample)",
    )
    rn.add_argument(
        "--begin",
        type=float,
        default=None,
        metavar="S",
        help="run SUMO alone (warm-up) until S seconds, then start VLP (default 0; a replay: its first sample)",
    )
    rn.add_argument("--overwrite", action="store_true", help="replace a previous run in --out")
    rn.add_argument(
        "--warm-cache",
        default=None,
        metavar="DIR",
        help="keep SUMO's state at --begin in DIR and load it on later runs of the same scenario, seed, "
        "demand and --begin (docs/cosim.md)",
    )
    rn.add_argument("--chunk-rows", type=int, default=200_000, help="rows per parquet part (default 200000)")
    rn.add_argument(
        "--measurements",
        action="store_true",
        help="also write the per-link measurement table (links/: bearing, range, SNR)",
    )
    rn.add_argument(
        "--availability",
        action="store_true",
        help="also write the relations table (leader, follower, adjacent, oncoming) and the availability report",
    )
    rn.add_argument(
        "--warnings",
        nargs="?",
        const="",
        default=None,
        metavar="SPEC",
        help="also compute collision warnings from the truth and each method (implies --availability; SPEC as "
        "'vvlp-sumo warnings --thresholds', default SSM's and NHTSA's thresholds; docs/warnings.md)",
    )
    rn.add_argument("--vlp-rate", type=float, default=None, metavar="HZ", help="VLP estimation rate (default 100 Hz)")
    rn.add_argument("--weather", default=None, help="clear, rain or fog")
    rn.add_argument("--daylight", default=None, help="night, indirect_sun or direct_sun")
    rn.add_argument(
        "--methods",
        default="all",
        help="comma-separated method names (built-in or of an installed package: docs/positioning.md), all (default: "
        "the eight built-in methods) and/or <method>_tracked",
    )
    rn.add_argument(
        "--fidelity",
        default=None,
        help="analytic (default), waveform (sampled signals) or bound (CRLBs only, no estimator: docs/availability.md)",
    )
    rn.add_argument("--seed", type=int, default=0, help="random seed for SUMO and the noise (default 0)")
    rn.add_argument(
        "--penetration",
        type=float,
        default=1.0,
        help="share of vehicles without a vlp.equipped param that are equipped (default 1)",
    )
    rn.add_argument(
        "--demand-scale", type=float, default=None, metavar="S", help="scale the traffic demand (SUMO --scale)"
    )
    rn.add_argument("--gui", action="store_true", help="watch the run in sumo-gui (needs a display; docs/cosim.md)")
    rn.add_argument(
        "--gui-speed",
        default="1",
        metavar="X|max",
        help="with --gui: X times real time (default 1), or max (as fast as possible)",
    )
    rn.add_argument("--gui-ego", metavar="ID", help="with --gui: the vehicle the view follows (default: ego)")
    rn.add_argument(
        "--gui-quit", action="store_true", help="with --gui: close sumo-gui at the end (default: it stays open)"
    )
    rn.add_argument(
        "--sumo-args",
        metavar='"ARGS"',
        help='options passed on to SUMO, e.g. --sumo-args "--window-size 1600,1000"',
    )
    rn.add_argument("--quiet", action="store_true", help="no progress bar")
    _add_control_args(rn)
    _add_config_args(rn)
    rn.set_defaults(func=_cmd_run)

    rs = sub.add_parser("resume", help="continue an unfinished run (killed or interrupted) in its --out folder")
    rs.add_argument("dir", metavar="DIR", help="the run's --out folder")
    rs.add_argument("--quiet", action="store_true", help="no progress bar")
    rs.set_defaults(func=_cmd_resume)

    rp = sub.add_parser("report", help="regenerate summary and figures of a finished run")
    rp.add_argument("dir", metavar="DIR", help="the run's --out folder")
    rp.set_defaults(func=_cmd_report)


def _add_control_args(rn) -> None:
    """The options of a controlled run: followers driving on a measured gap (docs/control.md)."""
    g = rn.add_argument_group("VLP in the loop (docs/control.md)")
    g.add_argument("--control", metavar="SPEC", help="drive the platoon's followers: acc[:h=1.2], ploeg, path")
    g.add_argument(
        "--source", metavar="SPEC", help="what the followers measure: truth (default), radar, v2v, vlp:METHOD"
    )
    g.add_argument("--source-latency", type=float, metavar="S", help="the measurements' latency (default 0)")
    g.add_argument("--outage", metavar="POLICY", help="hold, coast (default), fallback[:h=2], brake[:decel=..]")
    g.add_argument("--leader", metavar="PROFILE", help="the leader's speed profile (default the scenario's)")
    g.add_argument("--blackout", metavar="A-B", help="no measurement reaches the followers from A to B [s]")
    g.add_argument("--link", metavar="SPEC", help="the CACCs' V2V link: period=0.1,loss=0,timeout=0.5")


def _control_loop(args, methods: list[str]):
    """The run's control loop (None without --control); one-line errors for control options
    without --control."""
    names = ("source", "source_latency", "outage", "leader", "blackout", "link")
    if args.control is None:
        given = [n for n in names if getattr(args, n) is not None]
        if given:
            raise VvlpError(f"--{given[0].replace('_', '-')} needs --control (a controlled run)")
        return None
    from .control.loop import build_loop

    return build_loop(
        args.control,
        [m.name for m in methods],
        args.seed,
        source=args.source or "truth",
        latency_s=args.source_latency or 0.0,
        outage=args.outage or "coast",
        leader=args.leader,
        blackout=args.blackout,
        link=args.link or "",
    )


def _add_warnings_command(sub) -> None:
    """The sub-parser of ``warnings``: a run's collision warnings (docs/warnings.md)."""
    wr = sub.add_parser(
        "warnings", help="collision warnings of a run from the truth and each method (docs/warnings.md)"
    )
    wr.add_argument("dir", metavar="DIR", help="a run's --out folder, run with --warnings or --availability")
    wr.add_argument(
        "--thresholds",
        default=None,
        metavar="SPEC",
        help="comma-separated MEASURE<VALUE or MEASURE>VALUE, measures ttc, drac, mdrac, tgap "
        "(default: the run's --warnings, else SSM's and NHTSA's: ttc<3.0,ttc<2.1,drac>3.0,tgap<0.5)",
    )
    wr.add_argument(
        "--latency", type=float, default=0.0, metavar="S", help="the fixes' age when the ego uses them (default 0)"
    )
    wr.set_defaults(func=_cmd_warnings)


def _add_study(sub) -> None:
    """The sub-parser(s) of study run and study report."""
    st = sub.add_parser("study", help="fleet availability studies: sweeps of runs on local processes or Ray")
    st_sub = st.add_subparsers(dest="study_command", metavar="ACTION", parser_class=_Parser)
    srun = st_sub.add_parser("run", help="run a study file's missing runs, aggregate and report (docs/studies.md)")
    srun.add_argument("study", metavar="STUDY.toml", help="the study file")
    srun.add_argument("--out", required=True, metavar="DIR", help="the study folder (finished runs are kept)")
    srun.add_argument("--executor", default="local", help="local (worker processes, default) or ray")
    srun.add_argument("--processes", type=int, default=None, help="local workers / local Ray CPUs (default: cores)")
    srun.add_argument("--address", default=None, help="with --executor ray: the cluster's address (default: local)")
    srun.add_argument("--quiet", action="store_true", help="no progress bar")
    srun.set_defaults(func=_cmd_study_run)
    srep = st_sub.add_parser("report", help="regenerate a study's summary and figures")
    srep.add_argument("dir", metavar="DIR", help="the study folder")
    srep.add_argument("--method", default=None, help="the method the figures show (default: hybrid)")
    srep.set_defaults(func=_cmd_study_report)
    st.set_defaults(func=lambda a: (st.print_help(), 0)[1])


def _add_config(sub) -> None:
    """The sub-parser(s) of config show."""
    cf = sub.add_parser("config", help="configuration tools")
    cf_sub = cf.add_subparsers(dest="config_command", metavar="ACTION", parser_class=_Parser)
    show = cf_sub.add_parser("show", help="print the resolved configuration as TOML")
    _add_config_args(show)
    show.set_defaults(func=_cmd_config_show)
    cf.set_defaults(func=lambda a: (cf.print_help(), 0)[1])


#: Entry-point group of the commands other packages add (``import-interaction`` is this
#: distribution's own ``interaction_import``, which builds on vvlp_sumo and is not imported by it).
COMMANDS_GROUP = "vvlp_sumo.commands"


def _add_installed_commands(sub) -> None:
    """Each installed command's ``add_parser(sub)`` (entry points of :data:`COMMANDS_GROUP`); one
    that fails to load is left out with a one-line warning, the others work."""
    from importlib.metadata import entry_points

    for ep in sorted(entry_points(group=COMMANDS_GROUP), key=lambda e: e.name):
        try:
            ep.load()(sub)
        except Exception as exc:
            print(f"vvlp-sumo: warning: command {ep.name} ({ep.value}) not available: {exc}", file=sys.stderr)


def main(argv: Sequence[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = build_parser(argv)
    args = parser.parse_args(argv)
    if not hasattr(args, "func"):
        parser.print_help()
        return 0
    keep_freed_memory()  # every command allocates and frees large arrays over and over
    # SIGTERM (a scheduler, `kill`) ends a run like Ctrl-C: finished parts kept, resumable
    previous = signal.signal(signal.SIGTERM, _terminate)
    try:
        return int(args.func(args))
    except VvlpError as exc:
        print(f"vvlp-sumo: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("vvlp-sumo: interrupted", file=sys.stderr)
        return 130
    except SystemError as exc:  # a Ctrl-C inside a compiled kernel's loading (numba re-raises it)
        if not interrupted(exc):
            raise
        print("vvlp-sumo: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # output piped into e.g. head, which has quit: not an error of ours
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except OSError as exc:  # a folder or file the command cannot create, write or read
        where = exc.filename if exc.filename is not None else "file system"
        print(f"vvlp-sumo: error: {where}: {exc.strerror or exc}", file=sys.stderr)
        return 2
    finally:
        signal.signal(signal.SIGTERM, previous)


def _terminate(signum, frame) -> None:
    raise KeyboardInterrupt


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
