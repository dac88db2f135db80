"""Physical constants (SI). Exact values are the 2019 SI defining constants."""

#: Elementary charge [C] (SI 2019, exact).
ELEMENTARY_CHARGE_C = 1.602176634e-19
#: Boltzmann constant [J/K] (SI 2019, exact).
BOLTZMANN_J_PER_K = 1.380649e-23
#: Speed of light in vacuum [m/s] (SI, exact). Used by the `physics` preset; the survey's
#: simulator used the speed in air, 299 702 547 m/s (SURVEY_PRESET.md item 5).
SPEED_OF_LIGHT_VACUUM_M_PER_S = 299_792_458.0
#: Speed of light in air as used by the survey's simulator [m/s] (SURVEY_PRESET.md item 5).
SPEED_OF_LIGHT_AIR_SURVEY_M_PER_S = 299_702_547.0

#: Light separations of the survey's vehicles (paper Table "Simulator Setup Parameters"): the ego's
#: receiver separation L = its width 1.6 m, the target's TX separation = its width 1.5 m. Used by
#: the survey's relative-trajectory experiments (ES2-ES4) and the trajectory format's default.
PAPER_EGO_RX_SEPARATION_M = 1.6
PAPER_TARGET_TX_SEPARATION_M = 1.5
