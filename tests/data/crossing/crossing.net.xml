<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-18T19:06:59.982072+00:00 by Eclipse SUMO netconvert 1.28.0
<netconvertConfiguration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/netconvertConfiguration.xsd">

    <input>
        <node-files value="crossing.nod.xml"/>
        <edge-files value="crossing.edg.xml"/>
    </input>

    <output>
        <output-file value="crossing.net.xml"/>
    </output>

    <junctions>
        <no-turnarounds value="true"/>
    </junctions>

</netconvertConfiguration>
-->

<net version="1.20" junctionCornerDetail="5" limitTurnSpeed="5.50" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/net_file.xsd">

    <location netOffset="150.00,150.00" convBoundary="0.00,0.00,300.00,300.00" origBoundary="-150.00,-150.00,150.00,150.00" projParameter="!"/>

    <edge id=":C_0" function="internal">
        <lane id=":C_0_0" index="0" speed="6.51" length="9.03" shape="151.60,142.80 151.95,145.25 153.00,147.00 154.75,148.05 157.20,148.40"/>
    </edge>
    <edge id=":C_1" function="internal">
        <lane id=":C_1_0" index="0" speed="13.89" length="11.20" shape="151.60,142.80 151.60,154.00"/>
    </edge>
    <edge id=":C_2" function="internal">
        <lane id=":C_2_0" index="0" speed="13.89" length="11.20" shape="146.00,148.40 157.20,148.40"/>
    </edge>
    <edge id=":C_3" function="internal">
        <lane id=":C_3_0" index="0" speed="6.51" length="9.03" shape="146.00,148.40 148.45,148.75 150.20,149.80 151.25,151.55 151.60,154.00"/>
    </edge>

    <edge id="CE" from="C" to="E" priority="2">
        <lane id="CE_0" index="0" speed="13.89" length="142.80" shape="157.20,148.40 300.00,148.40"/>
    </edge>
    <edge id="CN" from="C" to="N" priority="1">
        <lane id="CN_0" index="0" speed="13.89" length="146.00" shape="151.60,154.00 151.60,300.00"/>
    </edge>
    <edge id="SC" from="S" to="C" priority="1">
        <lane id="SC_0" index="0" speed="13.89" length="142.80" shape="151.60,0.00 151.60,142.80"/>
    </edge>
    <edge id="WC" from="W" to="C" priority="2">
        <lane id="WC_0" index="0" speed="13.89" length="146.00" shape="0.00,148.40 146.00,148.40"/>
    </edge>

    <junction id="C" type="priority" x="150.00" y="150.00" incLanes="SC_0 WC_0" intLanes=":C_0_0 :C_1_0 :C_2_0 :C_3_0" shape="150.00,154.00 153.20,154.00 153.64,151.78 154.20,151.00 154.98,150.44 155.98,150.11 157.20,150.00 157.20,146.80 154.98,146.36 154.20,145.80 153.64,145.02 153.31,144.02 153.20,142.80 150.00,142.80 149.56,145.02 149.00,145.80 148.22,146.36 147.22,146.69 146.00,146.80 146.00,150.00 148.22,150.44 149.00,151.00 149.56,151.78 149.89,152.78">
        <request index="0" response="0100" foes="0100" cont="0"/>
        <request index="1" response="1100" foes="1100" cont="0"/>
        <request index="2" response="0000" foes="0011" cont="0"/>
        <request index="3" response="0000" foes="0010" cont="0"/>
    </junction>
    <junction id="E" type="dead_end" x="300.00" y="150.00" incLanes="CE_0" intLanes="" shape="300.00,146.80 300.00,150.00"/>
    <junction id="N" type="dead_end" x="150.00" y="300.00" incLanes="CN_0" intLanes="" shape="153.20,300.00 150.00,300.00"/>
    <junction id="S" type="dead_end" x="150.00" y="0.00" incLanes="" intLanes="" shape="150.00,0.00 153.20,0.00"/>
    <junction id="W" type="dead_end" x="0.00" y="150.00" incLanes="" intLanes="" shape="0.00,150.00 0.00,146.80"/>

    <connection from="SC" to="CE" fromLane="0" toLane="0" via=":C_0_0" dir="r" state="m"/>
    <connection from="SC" to="CN" fromLane="0" toLane="0" via=":C_1_0" dir="s" state="m"/>
    <connection from="WC" to="CE" fromLane="0" toLane="0" via=":C_2_0" dir="s" state="M"/>
    <connection from="WC" to="CN" fromLane="0" toLane="0" via=":C_3_0" dir="l" state="M"/>

    <connection from=":C_0" to="CE" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":C_1" to="CN" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":C_2" to="CE" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":C_3" to="CN" fromLane="0" toLane="0" dir="l" state="M"/>

</net>
