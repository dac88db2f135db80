"""``vvlp-sumo import-interaction``: the command of this package, registered with vvlp-sumo's
CLI through the entry-point group ``vvlp_sumo.commands`` (pyproject.toml)."""

from __future__ import annotations

import argparse
import sys


def add_parser(sub) -> None:
    """Add the ``import-interaction`` sub-command to the CLI's sub-parsers ``sub``."""
    im = sub.add_parser(
        "import-interaction",
        help="turn INTERACTION-dataset track files (+ Lanelet2 map) into a SUMO scenario that replays them",
    )
    im.add_argument(
        "tracks",
        nargs="+",
        metavar="TRACKS.csv",
        help="vehicle_tracks_NNN.csv, pedestrian_tracks_NNN.csv (same recording) or a v1.2 case file",
    )
    im.add_argument("--map", metavar="MAP.osm", help="the scenario's Lanelet2 map (.osm or .osm_xy)")
    im.add_argument("--case", type=float, metavar="ID", help="v1.2 case file: import this case only (default: each)")
    im.add_argument("--start-ms", type=int, metavar="T", help="first timestamp_ms to import")
    im.add_argument("--end-ms", type=int, metavar="T", help="last timestamp_ms to import")
    im.add_argument(
        "--pairs",
        metavar="ttc:S|FILE.csv",
        help="log only following pairs with minimum time-to-collision below S seconds, "
        "or the pairs of a timestamp_ms,ego,target CSV",
    )
    im.add_argument(
        "--background", type=float, metavar="VEH_PER_H", help="add SUMO-driven traffic: a flow per entry edge"
    )
    im.add_argument("--out", required=True, metavar="DIR", help="folder for the SUMO files")
    im.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """The command: import, print what was written and the warnings."""
    from .importer import import_interaction

    done, warnings = import_interaction(
        args.tracks,
        args.out,
        map_file=args.map,
        case=args.case,
        start_ms=args.start_ms,
        end_ms=args.end_ms,
        pairs=args.pairs,
        background_veh_h=args.background,
    )
    for w in warnings:
        print(f"vvlp-sumo: warning: {w}", file=sys.stderr)
    for scenario in done:
        print(scenario.describe())
        if scenario.pairs == 0:
            print(f"  note: no pair matches --pairs {args.pairs}: a run of it logs no estimates")
    return 0
