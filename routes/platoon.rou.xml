<?xml version="1.0" encoding="UTF-8"?>
<!-- platoon: a leader and four CACC followers; the leader (28 m/s) slows to 20 m/s where the
     speed limit drops after the curve. -->
<routes>
    <vType id="leader" length="5" width="1.8" accel="2.0" decel="4.0" sigma="0" maxSpeed="28">
        <param key="vlp.equipped" value="true"/>
    </vType>
    <vType id="cacc" length="5" width="1.8" accel="2.6" decel="4.5" sigma="0" carFollowModel="CACC"
           speedControlGainCACC="-0.4" gapClosingControlGainGap="0.005" gapClosingControlGainGapDot="0.05"
           gapControlGainGap="0.45" gapControlGainGapDot="0.0125" collisionAvoidanceGainGap="0.45"
           collisionAvoidanceGainGapDot="0.05" tau="0.6">
        <param key="vlp.equipped" value="true"/>
    </vType>
    <route id="road" edges="fast curve slow"/>
    <vehicle id="p0" type="leader" route="road" depart="0" departPos="120" departSpeed="28"/>
    <vehicle id="p1" type="cacc" route="road" depart="0" departPos="100" departSpeed="28"/>
    <vehicle id="p2" type="cacc" route="road" depart="0" departPos="80" departSpeed="28"/>
    <vehicle id="p3" type="cacc" route="road" depart="0" departPos="60" departSpeed="28"/>
    <vehicle id="p4" type="cacc" route="road" depart="0" departPos="40" departSpeed="28"/>
</routes>
