<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-14T05:33:34.208336+00:00 by Eclipse SUMO netconvert 1.28.0
<netconvertConfiguration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/netconvertConfiguration.xsd">

    <input>
        <node-files value="platoon.nod.xml"/>
        <edge-files value="platoon.edg.xml"/>
    </input>

    <output>
        <output-file value="platoon.net.xml"/>
        <output.street-names value="false"/>
    </output>

    <junctions>
        <no-turnarounds value="true"/>
    </junctions>

</netconvertConfiguration>
-->

<net version="1.20" junctionCornerDetail="5" limitTurnSpeed="5.50" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/net_file.xsd">

    <location netOffset="0.00,0.00" convBoundary="0.00,0.00,2200.00,150.00" origBoundary="0.00,0.00,2200.00,150.00" projParameter="!"/>

    <edge id=":p1_0" function="internal">
        <lane id=":p1_0_0" index="0" speed="30.00" length="0.11" shape="700.00,-1.60 700.11,-1.60"/>
    </edge>
    <edge id=":p2_0" function="internal">
        <lane id=":p2_0_0" index="0" speed="25.00" length="0.66" shape="1300.03,148.27 1300.21,148.34 1300.34,148.38 1300.47,148.40 1300.66,148.40"/>
    </edge>

    <edge id="curve" from="p1" to="p2" priority="-1" shape="700.00,0.00 1000.00,20.00 1300.00,150.00">
        <lane id="curve_0" index="0" speed="30.00" length="627.51" shape="700.11,-1.60 1000.38,18.42 1300.03,148.27"/>
    </edge>
    <edge id="fast" from="p0" to="p1" priority="-1">
        <lane id="fast_0" index="0" speed="30.00" length="700.00" shape="0.00,-1.60 700.00,-1.60"/>
    </edge>
    <edge id="slow" from="p2" to="p3" priority="-1">
        <lane id="slow_0" index="0" speed="20.00" length="899.34" shape="1300.66,148.40 2200.00,148.40"/>
    </edge>

    <junction id="p0" type="dead_end" x="0.00" y="0.00" incLanes="" intLanes="" shape="0.00,0.00 0.00,-3.20"/>
    <junction id="p1" type="priority" x="700.00" y="0.00" incLanes="fast_0" intLanes=":p1_0_0" shape="700.00,0.00 700.21,-3.19 700.00,-3.20">
        <request index="0" response="0" foes="0" cont="0"/>
    </junction>
    <junction id="p2" type="priority" x="1300.00" y="150.00" incLanes="curve_0" intLanes=":p2_0_0" shape="1300.66,150.00 1300.66,146.80 1299.39,149.74 1299.84,149.92 1300.01,149.96 1300.18,149.99 1300.39,150.00">
        <request index="0" response="0" foes="0" cont="0"/>
    </junction>
    <junction id="p3" type="dead_end" x="2200.00" y="150.00" incLanes="slow_0" intLanes="" shape="2200.00,146.80 2200.00,150.00"/>

    <connection from="curve" to="slow" fromLane="0" toLane="0" via=":p2_0_0" dir="s" state="M"/>
    <connection from="fast" to="curve" fromLane="0" toLane="0" via=":p1_0_0" dir="s" state="M"/>

    <connection from=":p1_0" to="curve" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":p2_0" to="slow" fromLane="0" toLane="0" dir="s" state="M"/>

</net>
