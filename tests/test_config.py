"""Configuration presets, TOML loading and validation."""

import pytest

from vvlp_sumo.config import Config, load_toml, preset, resolve, to_toml
from vvlp_sumo.errors import ConfigError


def test_presets_differ_only_by_named_switches():
    phys, survey = preset("physics"), preset("survey2023")
    assert phys.noise.model == "psd" and survey.noise.model == "survey_per_sample"
    assert survey.timing.window_length_s() == pytest.approx(1e-3)
    assert phys.timing.window_length_s() == pytest.approx(1 / 100)
    assert survey.weather.attenuation_db_per_m("fog") == 0.2
    assert phys.weather.attenuation_db_per_m("fog") == 0.3


def test_toml_overrides_field_by_field(tmp_path):
    p = tmp_path / "run.toml"
    p.write_text('preset = "survey2023"\n[tx]\npower_w = 1.5\n[weather]\ncondition = "rain"\n')
    cfg = load_toml(p)
    assert cfg.preset == "survey2023" and cfg.tx.power_w == 1.5
    assert cfg.weather.condition == "rain"
    assert cfg.noise.model == "survey_per_sample"  # untouched preset values stay


def test_shown_config_loads_back_identically(tmp_path):
    for name in ("physics", "survey2023"):
        p = tmp_path / f"{name}.toml"
        p.write_text(to_toml(preset(name)))
        assert load_toml(p) == preset(name)


@pytest.mark.parametrize(
    "body,needle",
    [
        ("[tx]\npowr_w = 2.0\n", "tx.powr_w"),
        ("[txx]\npower_w = 2.0\n", "txx"),
        ("[tx]\npower_w = 'two'\n", "tx.power_w"),
        ("[tx]\npower_w = -1.0\n", "tx.power_w = -1.0 is out of range; expected (0, inf]"),
        ("[weather]\ncondition = 'snow'\n", "clear, rain, fog"),
        ("preset = 'nope'\n", "preset"),
        ("[tx\n", "not valid TOML"),
    ],
)
def test_bad_toml_names_the_key_and_range(tmp_path, body, needle):
    p = tmp_path / "bad.toml"
    p.write_text(body)
    with pytest.raises(ConfigError) as err:
        load_toml(p)
    assert needle in str(err.value) and "bad.toml" in str(err.value)
    assert "\n" not in str(err.value)


def test_python_overrides_are_validated():
    with pytest.raises(ConfigError, match="timing.vlp_rate_hz"):
        Config().replace({"timing.vlp_rate_hz": 0.0})
    cfg = resolve("physics", None, {"daylight.condition": "direct_sun"})
    assert cfg.daylight.background_a() == pytest.approx(5100e-6)
