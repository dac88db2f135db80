<?xml version="1.0" encoding="UTF-8"?>
<!-- merge_braking: a vehicle merges from the on-ramp in front of the ego and brakes hard
     (the survey's ES5 situation). -->
<routes>
    <!-- the ego keeps its lane (no speed-gain or keep-right changes) at up to 25 m/s -->
    <vType id="car" length="5" width="1.8" accel="2.6" decel="4.5" emergencyDecel="9" sigma="0"
           maxSpeed="25" lcSpeedGain="0" lcKeepRight="0">
        <param key="vlp.equipped" value="true"/>
    </vType>
    <vType id="braker" length="5" width="1.8" accel="2.6" decel="7.5" emergencyDecel="9" sigma="0" lcAssertive="5">
        <param key="vlp.equipped" value="true"/>
    </vType>
    <route id="main" edges="main_in merge main_out"/>
    <route id="onramp" edges="ramp merge main_out"/>
    <vehicle id="ego" type="car" route="main" depart="0" departLane="0" departPos="250" departSpeed="20"/>
    <vehicle id="merger" type="braker" route="onramp" depart="0" departPos="190" departSpeed="20">
        <!-- hard stop after the merge: decelerates at up to 7.5 m/s^2 -->
        <stop lane="merge_1" endPos="150" duration="3"/>
    </vehicle>
</routes>
