<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-18T19:23:49.735207+00:00 by Eclipse SUMO netconvert 1.28.0
<netconvertConfiguration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/netconvertConfiguration.xsd">

    <input>
        <node-files value="straight_road.nod.xml"/>
        <edge-files value="straight_road.edg.xml"/>
    </input>

    <output>
        <output-file value="straight_road.net.xml"/>
        <output.street-names value="false"/>
    </output>

    <junctions>
        <no-turnarounds value="true"/>
    </junctions>

</netconvertConfiguration>
-->

<net version="1.20" junctionCornerDetail="5" limitTurnSpeed="5.50" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/net_file.xsd">

    <location netOffset="0.00,0.00" convBoundary="0.00,0.00,5000.00,0.00" origBoundary="0.00,0.00,5000.00,0.00" projParameter="!"/>

    <edge id="straight" from="s0" to="s1" priority="-1">
        <lane id="straight_0" index="0" speed="40.00" length="5000.00" shape="0.00,-1.60 5000.00,-1.60"/>
    </edge>

    <junction id="s0" type="dead_end" x="0.00" y="0.00" incLanes="" intLanes="" shape="0.00,0.00 0.00,-3.20"/>
    <junction id="s1" type="dead_end" x="5000.00" y="0.00" incLanes="straight_0" intLanes="" shape="5000.00,-3.20 5000.00,0.00"/>

</net>
