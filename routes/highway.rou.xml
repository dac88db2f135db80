<?xml version="1.0" encoding="UTF-8"?>
<!-- highway: background traffic on 3 lanes plus traffic from two on-ramps. Demand scales with
     SUMO's scale option (option demand-scale S of vvlp-sumo run); at scale 1 3000 veh/h enter
     upstream and 600 veh/h at each ramp, about 220 vehicles on the 6 km after a 250 s warm-up. -->
<routes>
    <vType id="car" length="5" width="1.8" accel="2.6" decel="4.5" sigma="0.5" speedDev="0.1"
           lcCooperative="0.8"/>
    <vType id="truck" length="12" width="2.5" accel="1.2" decel="4.0" sigma="0.5" vClass="truck"
           speedDev="0.05" maxSpeed="25">
        <param key="vlp.lightHeight" value="1.3"/>
        <param key="vlp.lightInset" value="0.2"/>
    </vType>
    <route id="through" edges="hw_in hw_merge hw_mid hw_merge2 hw_out"/>
    <route id="ramp" edges="onramp hw_merge hw_mid hw_merge2 hw_out"/>
    <route id="ramp2" edges="onramp2 hw_merge2 hw_out"/>
    <flow id="cars" type="car" route="through" begin="0" end="3600" vehsPerHour="2700"
          departLane="best" departSpeed="max" departPos="base"/>
    <flow id="trucks" type="truck" route="through" begin="0" end="3600" vehsPerHour="300"
          departLane="best" departSpeed="max"/>
    <flow id="ramp_cars" type="car" route="ramp" begin="0" end="3600" vehsPerHour="600"
          departLane="best" departSpeed="max"/>
    <flow id="ramp2_cars" type="car" route="ramp2" begin="0" end="3600" vehsPerHour="600"
          departLane="best" departSpeed="max"/>
</routes>
