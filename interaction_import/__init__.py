"""Import of INTERACTION-dataset trajectories for replay through the vvlp-sumo pipeline.

The importer itself is not written yet (it follows the SUMO plugin); this package exists so that
the distribution's layout is fixed from the start.
"""
