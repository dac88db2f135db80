"""Buildings block lines of sight (:mod:`vvlp_sumo.obstacles`), on hand-built polygons whose
blocked links are checked by hand; the road classes of a network file
(:mod:`vvlp_sumo.cosim.network`); both in a real SUMO run with a polygon file."""

import json
from pathlib import Path

import numpy as np
import pytest
from cli_helpers import cli
from table_checks import check_run_folder
from test_plugin_geometry import pipeline

from vvlp_sumo.cosim.network import lane_shapes, road_class, road_classes
from vvlp_sumo.cosim.plugin import Keep
from vvlp_sumo.obstacles import Obstacles, polygon_edges
from vvlp_sumo.reasons import Reason
from vvlp_sumo.recorder import read_run

#: a 10 m x 5 m footprint, x 0..10, y 20..25 (open: its last point is not the first)
BLOCK = [(0.0, 20.0), (10.0, 20.0), (10.0, 25.0), (0.0, 25.0)]


def test_outlines_are_closed_and_skip_zero_length_edges():
    edges = polygon_edges([BLOCK, BLOCK + [BLOCK[0]], [(1.0, 1.0), (1.0, 1.0), (2.0, 1.0)]])
    assert len(edges) == 4 + 4 + 2  # open and closed alike; the repeated point is no edge
    assert tuple(edges[3]) == (0.0, 25.0, 0.0, 20.0)  # the closing edge


@pytest.mark.parametrize(
    "p0,p1,blocked",
    [
        ((5.0, 0.0), (5.0, 40.0), True),  # straight through the block
        ((-0.01, 0.0), (-0.01, 40.0), False),  # 1 cm beside its west wall
        ((10.01, 30.0), (20.0, 10.0), False),  # past its south-east corner, outside
        ((5.0, 10.0), (5.0, 20.0), True),  # ends on the south wall (touching counts)
        ((2.0, 21.0), (8.0, 24.0), False),  # inside the footprint: no wall crossed
        ((-20.0, 22.0), (30.0, 22.0), True),  # across, entering and leaving through side walls
        ((np.nan, 0.0), (5.0, 40.0), False),  # an unknown pose blocks nothing
    ],
)
def test_a_link_is_blocked_exactly_when_it_crosses_an_outline(p0, p1, blocked):
    obstacles = Obstacles.from_polygons([BLOCK])
    assert obstacles.blocked(np.array([p0]), np.array([p1])).tolist() == [blocked]


def test_the_grid_finds_what_testing_every_wall_finds():
    """Random footprints over 2 km and random 50 m links: the binned search equals a test of
    every link against every wall (a wrong bin, offset or cell index misses walls)."""
    rng = np.random.default_rng(4)
    centres = rng.uniform(-1000, 1000, (300, 2))
    shapes = [c + rng.uniform(5, 40, 2) * np.array([[0, 0], [1, 0], [1, 1], [0, 1]]) for c in centres]
    obstacles = Obstacles.from_polygons(shapes, cell_m=25.0)
    p0 = rng.uniform(-1000, 1000, (4000, 2))
    p1 = p0 + 50.0 * np.stack([np.cos(a := rng.uniform(0, 2 * np.pi, 4000)), np.sin(a)], -1)
    brute = np.zeros(len(p0), bool)
    for shape in shapes:  # one polygon at a time, no grid to speak of (a single cell)
        brute |= Obstacles.from_polygons([shape], cell_m=1e6).blocked(p0, p1)
    got = obstacles.blocked(p0, p1)
    assert brute.sum() > 100  # the case is not empty
    assert np.array_equal(got, brute)


@pytest.mark.parametrize(
    "building_x_m,underground,linked",
    [
        ((-5.0, 5.0), None, False),  # across the lane between the two cars
        ((3.0, 10.0), None, True),  # beside the road
        ((-5.0, 5.0), ("ego", "target"), True),  # both in a tunnel below it
        ((-5.0, 5.0), ("ego",), False),  # only one in the tunnel: the wall is between them
    ],
)
def test_a_building_between_two_cars_blocks_their_links(building_x_m, underground, linked):
    """Two cars 20 m apart bumper to bumper in one lane (as the occluding-vehicle test): a
    building across the lane between them (y 10..14 m) leaves them no link; beside the road,
    or above a tunnel both drive in, it hides nothing."""
    cars = [("ego", 0.0, 0.0, 0.0, 0.0), ("target", 0.0, 25.0, 0.0, 0.0)]
    x0, x1 = building_x_m
    building = Obstacles.from_polygons([[(x0, 10.0), (x1, 10.0), (x1, 14.0), (x0, 14.0)]])
    plugin, idx, times = pipeline(cars, obstacles=building, keep=Keep(unseen=True))
    context = None
    if underground is not None:
        context = {"underground": np.array([c[0] in underground for c in cars])}
    counts = plugin.estimate(times, idx, np.ones(2, bool), context)
    assert counts == [2 if linked else 0] * len(times)
    assert plugin.link_reasons(idx[:1], idx[1:]).tolist() == [Reason.OK if linked else Reason.OCCLUDED]


@pytest.mark.parametrize(
    "edge_type,function,roundabout,expected",
    [
        ("highway.primary", "", False, "primary"),
        ("highway.primary_tunnel", "", False, "tunnel"),
        ("highway.motorway_bridge", "", False, "bridge"),
        ("highway.residential", "", True, "roundabout"),
        ("", "internal", False, "junction"),
        ("", "walkingarea", False, "walkingarea"),
        ("", "", False, "untyped"),
        ("my.tunnelish", "", False, "my.tunnelish"),  # a word, not a name part
    ],
)
def test_road_class_of_an_edge(edge_type, function, roundabout, expected):
    assert road_class(edge_type, function, roundabout) == expected


def test_road_classes_and_lanes_of_a_network_file(tmp_path):
    net = tmp_path / "n.net.xml"
    net.write_text(
        '<net><edge id=":j_0" function="internal"><lane id=":j_0_0" shape="0,0 1,1"/></edge>'
        '<edge id="a" type="highway.secondary_tunnel"><lane id="a_0" shape="0,0 10,0"/></edge>'
        '<edge id="b" type="highway.tertiary"><lane id="b_0" shape="10,0 20,0"/>'
        '<lane id="b_1" shape="10,3 20,3"/></edge>'
        '<edge id="c" type="highway.tertiary"><lane id="c_0" shape="20,0 30,5,1.5"/></edge>'
        '<roundabout nodes="x y" edges="c"/></net>'
    )
    assert road_classes(net) == {":j_0": "junction", "a": "tunnel", "b": "tertiary", "c": "roundabout"}
    shapes = lane_shapes(net)  # no junction-internal lane; a 3-D point's z dropped
    assert [s.tolist() for s in shapes] == [
        [[0, 0], [10, 0]],
        [[10, 0], [20, 0]],
        [[10, 3], [20, 3]],
        [[20, 0], [30, 5]],
    ]


def test_a_building_in_a_sumo_scenario_blocks_the_link_a_parking_lot_does_not(tmp_path):
    """Two cars following each other 20 m apart on a straight road, with a SUMO polygon file: a
    polygon of type "building" across the road between them leaves the follower no fix of its
    leader (the relation's reason OCCLUDED), one of type "parking" in the same place does not;
    the relations carry the road class of the ego's edge."""
    net = Path(__file__).parent / "data" / "straight" / "straight.net.xml"
    (tmp_path / "r.rou.xml").write_text(
        '<routes><vType id="car" length="5" width="1.8" maxSpeed="10" sigma="0" minGap="2"/>'
        '<route id="r" edges="road"/>'
        '<vehicle id="lead" type="car" route="r" depart="0" departPos="45" departSpeed="10"/>'
        '<vehicle id="follow" type="car" route="r" depart="0" departPos="20" departSpeed="10"/></routes>'
    )
    results = {}
    for kind in ("building", "parking"):
        # a wall across the road at x = 35.5..36.5 m: between the cars over the 0.5 s run (the
        # follower's front bumper reaches 25 m, the leader's rear 45 m)
        (tmp_path / f"{kind}.poly.xml").write_text(
            f'<additional><poly id="p" type="{kind}" color="1,0,0" fill="1" '
            'shape="35.5,-10 36.5,-10 36.5,10 35.5,10"/></additional>'
        )
        cfg = tmp_path / f"{kind}.sumocfg"
        cfg.write_text(
            f'<configuration><input><net-file value="{net}"/><route-files value="r.rou.xml"/>'
            f'<additional-files value="{kind}.poly.xml"/></input>'
            '<time><begin value="0"/><end value="60"/><step-length value="0.1"/></time></configuration>'
        )
        out = tmp_path / kind
        args = ("--duration", "0.5", "--methods", "hybrid", "--availability", "--out", str(out), "--quiet")
        r = cli("run", str(cfg), *args)
        assert r.returncode == 0, r.stderr
        assert check_run_folder(out) == {}
        results[kind] = (read_run(out).table("relations"), json.loads((out / "manifest.json").read_text()))
    blocked, manifest = results["building"]
    open_rel, open_manifest = results["parking"]
    assert manifest["obstacle_polygons"] == 1 and open_manifest["obstacle_polygons"] == 0
    lead = blocked[blocked["relation"].astype(str) == "leader"]
    assert len(lead) and (lead["link_reason"] == Reason.OCCLUDED).all()
    lead_open = open_rel[open_rel["relation"].astype(str) == "leader"]
    assert len(lead_open) and (lead_open["link_reason"] == Reason.OK).all()
    assert set(open_rel["road_class"].astype(str)) == {"untyped"}  # the hand-made net has no types
