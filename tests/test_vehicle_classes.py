"""Vehicle classes and parked vehicles in a real SUMO run (vvlp_sumo/cosim/vehicle_classes.py):
on the straight one-lane road of tests/data/straight, at night, everybody at 10 m/s:

    car (front bumper at 20 m) -> moto (motorcycle, 35 m) -> lead (car, 50 m) -> bike (bicycle, 65 m)

plus a car parked beside the road at 30 m. Expected by the class table: the motorcycle is a
target with one light (TX 1 only: the methods that need TX 2 have no fix) and never an ego; the
bicycle neither sends nor receives; the parked car takes no part (no row, no relation)."""

from pathlib import Path

import pytest

from vvlp_sumo.config import preset
from vvlp_sumo.cosim.runner import SumoRun
from vvlp_sumo.cosim.vehicle_classes import lights_per_face
from vvlp_sumo.errors import VvlpError
from vvlp_sumo.positioning import get_methods
from vvlp_sumo.reasons import Reason
from vvlp_sumo.recorder import read_table

NET = Path(__file__).parent / "data" / "straight" / "straight.net.xml"


def scenario(tmp_path: Path, parked_lights: str = "off") -> Path:
    vtypes = (
        '<vType id="car" vClass="passenger" length="5" width="1.8" maxSpeed="10" sigma="0" tau="0.5"/>'
        '<vType id="moto" vClass="motorcycle" length="2.2" width="0.8" maxSpeed="10" sigma="0" tau="0.5"/>'
        '<vType id="bike" vClass="bicycle" length="1.6" width="0.65" maxSpeed="10" sigma="0" tau="0.5"/>'
    )
    moving = "".join(
        f'<vehicle id="{vid}" type="{t}" route="r" depart="0" departPos="{pos}" departSpeed="10"/>'
        for vid, t, pos in (("bike", "bike", 65), ("lead", "car", 50), ("moto", "moto", 35), ("car", "car", 20))
    )
    parked = (
        '<vehicle id="parked" type="car" route="r" depart="0" departPos="29" departSpeed="0">'
        '<stop lane="road_0" endPos="30" parking="true" duration="1000"/></vehicle>'
    )
    (tmp_path / "c.rou.xml").write_text(f'<routes>{vtypes}<route id="r" edges="road"/>{parked}{moving}</routes>')
    (tmp_path / "c.sumocfg").write_text(
        f'<configuration><input><net-file value="{NET}"/><route-files value="c.rou.xml"/></input>'
        '<time><begin value="0"/><end value="60"/><step-length value="0.1"/></time></configuration>'
    )
    return tmp_path / "c.sumocfg"


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("classes")
    out = tmp / "run"
    cfg = preset("physics").replace({"daylight.condition": "night"})
    with SumoRun(
        scenario(tmp), cfg, get_methods("all"), begin_s=2.0, duration_s=2.0, out_dir=out, availability=True
    ) as r:
        r.run()
    return read_table(out, "estimates"), read_table(out, "relations")


def test_a_motorcycle_is_a_single_light_target_and_no_ego(run):
    est, _ = run
    moto = est[est["target"] == "moto"]
    assert len(moto) > 0 and not (est["ego"] == "moto").any()
    ok = moto.groupby("method", observed=True)["reason"].apply(lambda r: (r == Reason.OK).mean())
    for method in ("direct_bearing", "direct_range", "hybrid"):  # TX 1 of both receivers: fixed
        assert ok[method] > 0.9, (method, ok[method])
    for method in ("differential_bearing", "differential_range"):  # need TX 2: none
        assert ok[method] == 0.0, (method, ok[method])


def test_a_bicycle_and_a_parked_car_take_no_part(run):
    est, rel = run
    for vid in ("bike", "parked"):
        assert not ((est["ego"] == vid) | (est["target"] == vid)).any(), vid
        assert not ((rel["ego"] == vid) | (rel["target"] == vid)).any(), vid
    assert ((est["ego"] == "car") & (est["target"] == "moto")).any()  # the others still do


def test_parked_vehicles_can_keep_their_lights(tmp_path):
    out = tmp_path / "run"
    cfg = preset("physics").replace({"daylight.condition": "night", "lights.parked": "on"})
    with SumoRun(scenario(tmp_path), cfg, get_methods("hybrid"), begin_s=2.0, duration_s=1.0, out_dir=out) as r:
        r.run()
    est = read_table(out, "estimates")
    assert ((est["ego"] == "parked") | (est["target"] == "parked")).any()


def test_light_count_by_class_and_param():
    assert lights_per_face("passenger") == 2 and lights_per_face("truck") == 2 and lights_per_face("bus") == 2
    assert lights_per_face("motorcycle") == 1 and lights_per_face("bicycle") == 0
    assert lights_per_face("pedestrian") == 0 and lights_per_face("some_new_class") == 2
    assert lights_per_face("bicycle", "1") == 1
    with pytest.raises(VvlpError, match="vlp.lightCount='3'"):
        lights_per_face("passenger", "3", "v7")
