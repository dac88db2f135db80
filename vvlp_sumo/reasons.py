"""Reason codes that go with every NaN ("no value") in vvlp-sumo.

A missing measurement or fix is never a placeholder number: its value is NaN and a reason code
from this one enum says why. Codes are stored as small integers in tables (column ``reason``)
and their names are documented in docs/schema.md.
"""

from enum import IntEnum


class Reason(IntEnum):
    OK = 0
    #: The TX is outside the receiver's usable field of view (QRX response saturates).
    OUT_OF_FOV = 1
    #: Another vehicle's footprint blocks the line of sight.
    OCCLUDED = 2
    #: The received signal is below the detection threshold derived from the noise model.
    BELOW_THRESHOLD = 3
    #: The TX radiation pattern is zero toward the receiver (behind the lamp, outside a table).
    PATTERN_ZERO = 4
    #: The TX is behind the receiver's face (incidence angle >= 90 deg).
    BEHIND_RECEIVER = 5
    #: A method needs a second link (second RX, second TX or previous measurement) that is missing.
    NO_SECOND_LINK = 6
    #: The geometry makes the estimate undefined (parallel bearings, negative discriminant), or
    #: the method's CRLB is not finite there (singular Fisher information: coordinates kept).
    DEGENERATE_GEOMETRY = 7
    #: Beyond the configured maximum range.
    OUT_OF_RANGE = 8
    #: A fix outside what the receivers could see (beyond the maximum range or outside both
    #: receivers' field of view, by the pair stage's margins): its coordinates are kept, but it
    #: does not count as a fix.
    IMPLAUSIBLE = 9
    #: The ego or the target carries no VLP equipment (fleet penetration, ``vlp.equipped``).
    NOT_EQUIPPED = 10
    #: The target's lights facing the ego are off (the fleet's lights policy, ``vlp.lights``).
    LIGHTS_OFF = 11
    #: A fix whose predicted error (std plus mobility-induced error) is not below the survey's
    #: cm-level 10 cm (availability tables only).
    NOT_CM_LEVEL = 12
    #: The truth at the fix's error reference is not known: the ego or the target left the
    #: simulation (or the run ended) before it. The fix is kept but cannot be scored.
    NO_TRUTH = 13
    #: Trilateration's range circles do not meet (a negative discriminant: the two ranges differ
    #: by more than the baseline, or their sum is shorter): no real fix. Noisy ranges of a target
    #: near the receivers' axis produce it; counted so a method's std is not silently over the
    #: fixes that exist only.
    NO_INTERSECTION = 14
