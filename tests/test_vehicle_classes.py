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


@pytest.mark.parametrize("with_person", [True, False])
def test_a_pedestrian_between_two_cars_occludes(tmp_path, with_person):
    """A person standing on the road between two cars 20 m apart (SUMO's person domain, 0.48 m
    wide on the centre line) blocks the two links that cross the centre line, not the two along
    the sides (lights 0.75 m off it); without the person no link is blocked. Persons are no
    vehicles in the tables."""
    person = (
        '<person id="walker" depart="0" departPos="40"><stop lane="road_0" endPos="40" duration="100"/></person>'
        if with_person
        else ""
    )
    (tmp_path / "p.rou.xml").write_text(
        '<routes><vType id="car" length="5" width="1.8" maxSpeed="10" sigma="0"/><route id="r" edges="road"/>'
        '<vehicle id="lead" type="car" route="r" depart="0" departPos="55" departSpeed="0">'
        '<stop lane="road_0" endPos="55" duration="100"/></vehicle>'
        '<vehicle id="car" type="car" route="r" depart="0" departPos="30" departSpeed="0">'
        f'<stop lane="road_0" endPos="30" duration="100"/></vehicle>{person}</routes>'
    )
    (tmp_path / "p.sumocfg").write_text(
        f'<configuration><input><net-file value="{NET}"/><route-files value="p.rou.xml"/></input>'
        '<time><begin value="0"/><end value="60"/><step-length value="0.1"/></time></configuration>'
    )
    out = tmp_path / "run"
    cfg = preset("physics").replace({"daylight.condition": "night"})
    with SumoRun(tmp_path / "p.sumocfg", cfg, get_methods("hybrid"), begin_s=3.0, duration_s=0.5, out_dir=out,
                 measurements=True) as r:  # fmt: skip
        while not r.finished:
            if with_person:  # SUMO stands a waiting person at the lane's edge: onto the centre line
                r.sumo.person.moveToXY("walker", "", 40.0, -1.6, 90.0, keepRoute=2)
            r.step()
    links = read_table(out, "links")
    # (from the second step on: moveToXY takes effect at the step after it is called)
    pair = links[(links["ego"] == "car") & (links["target"] == "lead") & (links["time_s"] > 3.2 + 1e-9)]
    assert len(pair) > 0
    occluded = (pair["range_reason"] == Reason.OCCLUDED).groupby([pair["rx"], pair["tx"]]).mean()
    if with_person:
        assert occluded[(1, 2)] == 1.0 and occluded[(2, 1)] == 1.0  # across the centre line
        assert occluded[(1, 1)] == 0.0 and occluded[(2, 2)] == 0.0  # along the sides
    else:
        assert (occluded == 0.0).all()
    est = read_table(out, "estimates")
    assert not est["ego"].astype(str).str.startswith("person:").any()
