"""vvlp-sumo: vehicular visible light positioning (VLP) co-simulation for Eclipse SUMO.

The physics follows the survey "Vehicular Visible Light Positioning for Collision Avoidance and
Platooning: A Survey" (Soner et al.); see docs/physics.md for the equation behind every model.

Data flow (one direction): traffic source -> geometry -> optical channel (:mod:`vvlp_sumo.channel`,
:mod:`vvlp_sumo.optics`) -> measurements -> positioning -> metrics/logs -> studies/reports.
"""

__version__ = "0.2.0"
