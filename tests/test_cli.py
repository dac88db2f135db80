"""The vvlp-sumo command: help, version, channel, config show and one-line errors."""

import pandas as pd
import pytest
from cli_helpers import cli as run

from vvlp_sumo import __version__
from vvlp_sumo.cli import main


def test_help_and_version():
    out = run("--help")
    assert out.returncode == 0 and "channel" in out.stdout
    out = run("--version")
    assert out.returncode == 0 and __version__ in out.stdout


def test_help_texts_say_the_defaults_the_code_has():
    """`paper --help` names each experiment's default iterations, `run --help` every fidelity."""
    import re

    from vvlp_sumo.config import MeasureConfig
    from vvlp_sumo.paper import EXPERIMENTS, get_experiment

    text = " ".join(run("paper", "--help").stdout.split())
    for name in EXPERIMENTS:
        assert re.search(rf"\b{name} {get_experiment(name).default_iterations}\b", text), name
    text = " ".join(run("run", "--help").stdout.split())
    fidelity = next(f for f in MeasureConfig.__dataclass_fields__.values() if f.name == "fidelity")
    for choice in fidelity.metadata["choices"]:
        assert choice in text.rsplit("--fidelity", 1)[1][:300], choice  # its option text, not the usage


def test_channel_sweep_table_csv_and_plot(tmp_path, capsys):
    csv, png = tmp_path / "lb.csv", tmp_path / "lb.png"
    assert main(["channel", "--range", "5:20:5", "--preset", "survey2023", "--csv", str(csv), "--plot", str(png)]) == 0
    table = pd.read_csv(csv)
    assert len(table) == 4 * 3 * 3  # distances x weathers x daylights
    clear_night = table[(table.weather == "clear") & (table.daylight == "night")]
    assert list(clear_night.power_uw.round(2)) == pytest.approx([5.89, 1.47, 0.65, 0.37], abs=0.01)
    assert png.stat().st_size > 10_000
    assert "snr_db" in capsys.readouterr().out


def test_channel_single_point_off_axis(tmp_path):
    """--tx x,y,z is the TX position in the receiver-face frame, every coordinate of it: the row
    equals the link budget computed here at that point, and its distance and bearing are the
    point's (bearing atan2(x, y), the QRX's lateral angle)."""
    import numpy as np

    from vvlp_sumo.config import preset
    from vvlp_sumo.report.link_budget import link_budget_table

    csv = tmp_path / "one.csv"
    assert main(["channel", "--tx", "1.5,8,0.3", "--weather", "fog", "--daylight", "night", "--csv", str(csv)]) == 0
    row = pd.read_csv(csv)
    assert len(row) == 1 and row.loc[0, "weather"] == "fog" and row.loc[0, "reason"] == "OK"
    assert (row.loc[0, "x_m"], row.loc[0, "y_m"], row.loc[0, "z_m"]) == (1.5, 8.0, 0.3)
    assert row.loc[0, "distance_m"] == pytest.approx(np.sqrt(1.5**2 + 8**2 + 0.3**2), rel=1e-12)
    assert row.loc[0, "bearing_deg"] == pytest.approx(np.degrees(np.arctan2(1.5, 8.0)), rel=1e-12)
    expected = link_budget_table(preset("physics"), np.array([[1.5, 8.0, 0.3]]), ["fog"], ["night"])
    for col in ("power_uw", "power_a_uw", "power_c_uw", "snr_db", "delay_ns"):
        assert row.loc[0, col] == pytest.approx(expected.loc[0, col], rel=1e-12), col


@pytest.mark.parametrize(
    "args,needle",
    [
        (["channel", "--weather", "snow"], "snow"),
        (["channel", "--daylight", "dusk"], "dusk"),
        (["channel", "--preset", "fast"], "fast"),
        (["channel", "--range", "5:1:1"], "--range"),
        (["channel", "--set", "tx.power_w=-2"], "tx.power_w"),
        (["channel", "--bogus"], "--bogus"),
    ],
)
def test_bad_input_is_one_line_without_traceback(args, needle):
    out = run(*args)
    assert out.returncode != 0
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0], out.stderr
    assert "Traceback" not in out.stderr


def test_misspelt_toml_key_via_cli(tmp_path):
    p = tmp_path / "my.toml"
    p.write_text("[qrx]\nresponsivity = 0.4\n")
    out = run("channel", "--config", str(p))
    assert out.returncode != 0
    assert out.stderr.count("\n") == 1 and "qrx.responsivity" in out.stderr and "my.toml" in out.stderr


def test_config_show_prints_resolved_toml():
    out = run("config", "show", "--preset", "survey2023")
    assert out.returncode == 0
    assert 'preset = "survey2023"' in out.stdout and 'model = "survey_per_sample"' in out.stdout


def test_paper_experiments_are_a_registry():
    """`vvlp-sumo paper` dispatches through the registry: every listed experiment has its module's
    EXPERIMENT with its name and defaults; an unknown one is a one-line error."""
    import pytest

    from vvlp_sumo.errors import VvlpError
    from vvlp_sumo.paper import EXPERIMENTS, get_experiment

    assert list(EXPERIMENTS) == ["es1", "es2", "es3", "es4", "es5", "es6", "es7"]
    for name in EXPERIMENTS:
        exp = get_experiment(name)
        assert exp.name == name and exp.default_iterations >= 50 and callable(exp.run) and callable(exp.summary)
    with pytest.raises(VvlpError, match="es9"):
        get_experiment("es9")


def test_config_show_cites_files_in_the_repository():
    """Every file the configuration's comments cite (PHYSICS.md, SURVEY_PRESET.md) is in the
    repository, where the header says (docs/spec/)."""
    import re
    from pathlib import Path

    out = run("config", "show", "--preset", "survey2023")
    assert out.returncode == 0 and "docs/spec/" in out.stdout
    root = Path(__file__).resolve().parents[1]
    cited = set(re.findall(r"\b([A-Z_]+\.md)\b", out.stdout))
    assert cited >= {"PHYSICS.md", "SURVEY_PRESET.md"}
    for name in cited:
        assert (root / "docs" / "spec" / name).is_file(), name
