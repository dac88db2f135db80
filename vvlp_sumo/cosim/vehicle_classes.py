"""What a SUMO vehicle class carries for VLP (ours; docs/real_networks.md "Vehicle classes").

A VLC unit is an LED light with a co-located receiver (PHYSICS.md A2): a face with two lights has
the two receivers a position fix needs (an ego), a face with one light only sends (a target whose
TX 1 is that light, on the centre line), a vehicle without lights neither sends nor receives and
is an occluder only. Per vClass:

- 2 lights per face (ego and target): passenger, private, taxi, evehicle, emergency, authority,
  army, vip, custom1/2, delivery, truck, trailer, bus, coach;
- 1 (a head and a tail light on the centre line; target only): motorcycle, moped;
- 0 (occluder only): bicycle, pedestrian, wheelchair, scooter, tram, the rail classes, ship,
  aircraft, drone, container, cable car.

An unknown class counts as a car (2). ``<param key="vlp.lightCount" value="0|1|2"/>`` on a
vehicle or its vType overrides the class; ``vlp.equipped`` and the fleet penetration then decide
whether a vehicle with lights takes part at all (runner).
"""

from __future__ import annotations

from ..errors import VvlpError

#: lights per face of the classes that are not car-like (every other class: 2)
CLASS_LIGHTS = {
    "motorcycle": 1,
    "moped": 1,
    "bicycle": 0,
    "pedestrian": 0,
    "tram": 0,
    "rail_urban": 0,
    "rail": 0,
    "rail_electric": 0,
    "rail_fast": 0,
    "cable_car": 0,
    "subway": 0,
    "aircraft": 0,
    "ship": 0,
    "container": 0,
    "drone": 0,
    "wheelchair": 0,
    "scooter": 0,
}
CAR_LIGHTS = 2


def lights_per_face(vclass: str, param: str = "", vid: str = "?") -> int:
    """Lights per face of a vehicle of ``vclass``: the ``vlp.lightCount`` param text if set,
    else the class's (:data:`CLASS_LIGHTS`, cars 2)."""
    text = param.strip()
    if text:
        if text not in ("0", "1", "2"):
            raise VvlpError(f"vehicle {vid}: param vlp.lightCount={text!r}: expected 0, 1 or 2")
        return int(text)
    return CLASS_LIGHTS.get(vclass, CAR_LIGHTS)
