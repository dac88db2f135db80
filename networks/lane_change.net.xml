<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-14T05:33:33.601963+00:00 by Eclipse SUMO netconvert 1.28.0
<netconvertConfiguration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/netconvertConfiguration.xsd">

    <input>
        <node-files value="lane_change.nod.xml"/>
        <edge-files value="lane_change.edg.xml"/>
    </input>

    <output>
        <output-file value="lane_change.net.xml"/>
        <output.street-names value="false"/>
    </output>

    <junctions>
        <no-turnarounds value="true"/>
    </junctions>

</netconvertConfiguration>
-->

<net version="1.20" junctionCornerDetail="5" limitTurnSpeed="5.50" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/net_file.xsd">

    <location netOffset="0.00,0.00" convBoundary="0.00,0.00,1200.00,0.00" origBoundary="0.00,0.00,1200.00,0.00" projParameter="!"/>

    <edge id=":drop_0" function="internal">
        <lane id=":drop_0_0" index="0" speed="33.33" length="8.00" shape="596.00,-1.60 604.00,-1.60"/>
    </edge>

    <edge id="narrow" from="drop" to="end" priority="-1">
        <lane id="narrow_0" index="0" speed="33.33" length="596.00" shape="604.00,-1.60 1200.00,-1.60"/>
    </edge>
    <edge id="road" from="start" to="drop" priority="-1">
        <lane id="road_0" index="0" speed="33.33" length="596.00" shape="0.00,-4.80 596.00,-4.80"/>
        <lane id="road_1" index="1" speed="33.33" length="596.00" shape="0.00,-1.60 596.00,-1.60"/>
    </edge>

    <junction id="drop" type="priority" x="600.00" y="0.00" incLanes="road_0 road_1" intLanes=":drop_0_0" shape="604.00,0.00 604.00,-3.20 600.97,-4.03 599.03,-5.57 597.79,-6.16 596.00,-6.40 596.00,0.00">
        <request index="0" response="0" foes="0" cont="0"/>
    </junction>
    <junction id="end" type="dead_end" x="1200.00" y="0.00" incLanes="narrow_0" intLanes="" shape="1200.00,-3.20 1200.00,0.00"/>
    <junction id="start" type="dead_end" x="0.00" y="0.00" incLanes="" intLanes="" shape="0.00,0.00 0.00,-6.40"/>

    <connection from="road" to="narrow" fromLane="1" toLane="0" via=":drop_0_0" dir="s" state="M"/>

    <connection from=":drop_0" to="narrow" fromLane="0" toLane="0" dir="s" state="M"/>

</net>
