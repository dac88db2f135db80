"""Small SUMO scenarios written by tests (real SUMO files, no mocks)."""

from pathlib import Path

STRAIGHT_NET = Path(__file__).parent / "data" / "straight" / "straight.net.xml"


def teleport_scenario(folder: Path) -> Path:
    """A car stuck behind a stopped one on the straight road: SUMO teleports it (waiting 3 s, at
    9.7 s; beyond the end of its route, so it leaves) and warns about it. Returns the .sumocfg."""
    (folder / "t.rou.xml").write_text(
        '<routes><vType id="car" length="5" width="1.8" maxSpeed="20" sigma="0"/><route id="r" edges="road"/>'
        '<vehicle id="blocker" type="car" route="r" depart="0" departPos="60" departSpeed="0">'
        '<stop lane="road_0" endPos="60" duration="1000"/></vehicle>'
        '<vehicle id="stuck" type="car" route="r" depart="0" departPos="40" departSpeed="0"/></routes>'
    )
    cfg = folder / "t.sumocfg"
    cfg.write_text(
        f'<configuration><input><net-file value="{STRAIGHT_NET}"/><route-files value="t.rou.xml"/></input>'
        '<time><begin value="0"/><end value="30"/><step-length value="0.1"/></time>'
        '<processing><time-to-teleport value="3"/></processing></configuration>'
    )
    return cfg


CROSSING_NET = Path(__file__).parent / "data" / "crossing" / "crossing.net.xml"


def crossing_scenario(folder: Path) -> Path:
    """Two cars at 10 m/s reaching the crossing's centre together, the one from the south
    ignoring the right of way: a junction collision (SUMO checks junctions, warns, goes on).
    The caller keeps both at 10 m/s (speed mode 0: no braking). Returns the .sumocfg."""
    (folder / "x.rou.xml").write_text(
        '<routes><vType id="car" length="4.5" width="1.8" maxSpeed="10" sigma="0" speedFactor="1"/>'
        '<vehicle id="main" type="car" depart="0" departSpeed="10"><route edges="WC CE"/></vehicle>'
        '<vehicle id="side" type="car" depart="0" departSpeed="10"><route edges="SC CN"/></vehicle></routes>'
    )
    cfg = folder / "x.sumocfg"
    cfg.write_text(
        f'<configuration><input><net-file value="{CROSSING_NET}"/><route-files value="x.rou.xml"/></input>'
        '<time><begin value="0"/><end value="30"/><step-length value="0.1"/></time>'
        '<processing><collision.action value="warn"/><collision.check-junctions value="true"/>'
        '<collision.mingap-factor value="0"/></processing></configuration>'
    )
    return cfg
