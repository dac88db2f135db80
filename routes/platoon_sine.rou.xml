<?xml version="1.0" encoding="UTF-8"?>
<!-- platoon_sine: 8 cars on a straight road; the leader drives 100 km/h +- 10 km/h at 0.2 Hz from 5 s (Plexe's sinusoid case). The followers (control.role follower) drive on the controller and measurement
     source a controlled run names (docs/control.md); they start at the
     controller's spacing. maxSpeed is the followers' cruise speed; minGap 0: SUMO's gap is the bumper gap. -->
<routes>
    <vType id="leader" length="4" width="1.8" accel="2.5" decel="9" minGap="0" sigma="0" speedFactor="1" maxSpeed="36.1111">
        <param key="vlp.equipped" value="true"/>
    </vType>
    <vType id="follower" length="4" width="1.8" accel="2.5" decel="9" minGap="0" sigma="0" speedFactor="1" maxSpeed="36.1111">
        <param key="vlp.equipped" value="true"/>
    </vType>
    <route id="road" edges="straight"/>
    <vehicle id="c0" type="leader" route="road" depart="0" departPos="500" departSpeed="27.7778">
        <param key="control.role" value="leader"/>
        <param key="control.profile" value="sine:mean=27.7778,amplitude=2.7778,frequency=0.2,start=5"/>
    </vehicle>
    <vehicle id="c1" type="follower" route="road" depart="0" departPos="455" departSpeed="27.7778">
        <param key="control.role" value="follower"/>
    </vehicle>
    <vehicle id="c2" type="follower" route="road" depart="0" departPos="410" departSpeed="27.7778">
        <param key="control.role" value="follower"/>
    </vehicle>
    <vehicle id="c3" type="follower" route="road" depart="0" departPos="365" departSpeed="27.7778">
        <param key="control.role" value="follower"/>
    </vehicle>
    <vehicle id="c4" type="follower" route="road" depart="0" departPos="320" departSpeed="27.7778">
        <param key="control.role" value="follower"/>
    </vehicle>
    <vehicle id="c5" type="follower" route="road" depart="0" departPos="275" departSpeed="27.7778">
        <param key="control.role" value="follower"/>
    </vehicle>
    <vehicle id="c6" type="follower" route="road" depart="0" departPos="230" departSpeed="27.7778">
        <param key="control.role" value="follower"/>
    </vehicle>
    <vehicle id="c7" type="follower" route="road" depart="0" departPos="185" departSpeed="27.7778">
        <param key="control.role" value="follower"/>
    </vehicle>
</routes>
