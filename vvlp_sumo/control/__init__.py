"""VLP in the loop: platoon and ACC followers driving on a measured gap (docs/control.md).

One way through: the leader's speed profile (:mod:`.profiles`) and each follower's measurement
source (:mod:`.sources`: truth, radar, V2V/GNSS, VLP) feed a controller (:mod:`.acc`,
:mod:`.ploeg`, :mod:`.path_cacc`) whose command passes the engine lag (:mod:`.engine`) into
SUMO each step (:mod:`.loop`); :mod:`.metrics` measures string stability and safety against
the truth.
"""
