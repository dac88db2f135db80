"""Import of INTERACTION-dataset trajectories for replay through the vvlp-sumo pipeline.

``vvlp-sumo import-interaction TRACKS.csv [--map MAP.osm] --out DIR`` (docs/interaction.md):
:mod:`.tracks` reads and validates the track files, :mod:`.lanelet_map` reads the Lanelet2 map,
:mod:`.threats` finds following pairs with a collision threat, :mod:`.sumo_files` writes the
SUMO network, routes, .sumocfg and the replay table that :mod:`vvlp_sumo.cosim.replay` moves
through SUMO.
"""

from .importer import ImportedScenario, import_interaction

__all__ = ["ImportedScenario", "import_interaction"]
