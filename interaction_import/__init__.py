"""Import of INTERACTION-dataset trajectories for replay through the vvlp-sumo pipeline.

``vvlp-sumo import-interaction TRACKS.csv [--map MAP.osm] --out DIR`` (docs/interaction.md):
:mod:`vvlp_sumo.interaction_tracks` reads and validates the track files (ES5 reads them too),
:mod:`.lanelet_map` reads the Lanelet2 map, :mod:`.threats` finds following pairs with a
collision threat, :mod:`.sumo_files` writes the SUMO network, routes, .sumocfg and the replay
table that :mod:`vvlp_sumo.cosim.replay` moves through SUMO; :mod:`.command` is the CLI command,
which ``vvlp-sumo`` finds through the entry-point group ``vvlp_sumo.commands`` (this package
builds on vvlp_sumo, never the other way round).
"""

from .importer import ImportedScenario, import_interaction

__all__ = ["ImportedScenario", "import_interaction"]
