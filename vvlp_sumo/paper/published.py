"""Published numbers of the survey (as recorded in docs/spec/SURVEY_PRESET.md) that the
``survey2023`` preset is compared with in docs/validation.md and the ``paper`` experiments."""

#: ES1: range [m] -> std [m] of (auto-digital clear night, auto-digital rain + direct sun,
#: DFT clear night, DFT rain + direct sun), 100 iterations.
ES1_STD_M = {
    2.577: (2.0e-3, 1.2e-2, 2.19e-5, 1.92e-4),
    5.754: (1.1e-2, 2.8e-2, 9.98e-5, 1.01e-3),
    10.490: (1.9e-2, 4.7e-2, 3.29e-4, 3.62e-3),
    19.990: (3.7e-2, 1.08e-1, 1.20e-3, 1.51e-2),
}
ES1_CONDITIONS = (
    ("autodigital", "clear", "night"),
    ("autodigital", "rain", "direct_sun"),
    ("dft", "clear", "night"),
    ("dft", "rain", "direct_sun"),
)

#: Per link, static, on axis, 1 ms window, clear (TX L to RX L): y [m] -> (range std [m],
#: bearing std [deg]) for day with indirect sun and for night.
PER_LINK_STD = {
    "indirect_sun": {5.0: (1.86e-3, 0.0054), 10.0: (6.98e-3, 0.0216), 20.0: (27.1e-3, 0.0796)},
    "night": {5.0: (1.05e-3, 0.0030), 10.0: (2.74e-3, 0.0083), 20.0: (8.40e-3, 0.0263)},
}
