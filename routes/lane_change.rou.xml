<?xml version="1.0" encoding="UTF-8"?>
<!-- lane_change: the target (right lane, which ends) passes into the ego's lane ahead of it. -->
<routes>
    <!-- both cruise at 25 m/s (maxSpeed), so the target stays close ahead of the ego -->
    <vType id="car" length="5" width="1.8" accel="2.6" decel="4.5" sigma="0" maxSpeed="25">
        <param key="vlp.equipped" value="true"/>
    </vType>
    <route id="through" edges="road narrow"/>
    <vehicle id="ego" type="car" route="through" depart="0" departLane="1" departPos="100" departSpeed="25"/>
    <vehicle id="target" type="car" route="through" depart="0" departLane="0" departPos="114" departSpeed="25"/>
</routes>
