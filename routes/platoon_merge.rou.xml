<?xml version="1.0" encoding="UTF-8"?>
<!-- platoon_merge: an ACC follower behind a leader at 72 km/h on the main road of merge_braking;
     a car SUMO drives (not controlled) comes up the on-ramp and cuts into the gap between them,
     so that the follower's predecessor changes from the leader to the merger at a fraction of
     the time gap it keeps (docs/control.md). Run it controlled (e.g. the ACC, h = 1.2 s): the follower
     (control.role follower) drives on the controller and measurement source the run names,
     placed at the controller's spacing behind the leader. minGap 0: SUMO's gap is the bumper gap. -->
<routes>
    <vType id="leader" length="5" width="1.8" accel="2.6" decel="9" minGap="0" sigma="0" speedFactor="1"
           maxSpeed="25" lcSpeedGain="0" lcKeepRight="0" lcStrategic="-1">
        <param key="vlp.equipped" value="true"/>
    </vType>
    <vType id="follower" length="5" width="1.8" accel="2.6" decel="9" minGap="0" sigma="0" speedFactor="1"
           maxSpeed="25" lcSpeedGain="0" lcKeepRight="0" lcStrategic="-1">
        <param key="vlp.equipped" value="true"/>
    </vType>
    <!-- the merger takes the gap SUMO's lane-change model finds safe enough (assertive) -->
    <vType id="merger" length="5" width="1.8" accel="2.6" decel="4.5" emergencyDecel="9" sigma="0" speedFactor="1"
           maxSpeed="20" lcAssertive="5" lcCooperative="0" lcSpeedGain="0" lcKeepRight="0">
        <param key="vlp.equipped" value="true"/>
    </vType>
    <route id="main" edges="main_in merge main_out"/>
    <route id="onramp" edges="ramp merge main_out"/>
    <vehicle id="c0" type="leader" route="main" depart="0" departLane="0" departPos="150" departSpeed="20">
        <param key="control.role" value="leader"/>
        <param key="control.profile" value="constant:mean=20"/>
    </vehicle>
    <vehicle id="c1" type="follower" route="main" depart="0" departLane="0" departPos="100" departSpeed="20">
        <param key="control.role" value="follower"/>
    </vehicle>
    <vehicle id="merger" type="merger" route="onramp" depart="0" departPos="40" departSpeed="20"/>
</routes>
