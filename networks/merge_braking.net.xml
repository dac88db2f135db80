<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-14T05:33:33.904190+00:00 by Eclipse SUMO netconvert 1.28.0
<netconvertConfiguration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/netconvertConfiguration.xsd">

    <input>
        <node-files value="merge_braking.nod.xml"/>
        <edge-files value="merge_braking.edg.xml"/>
    </input>

    <output>
        <output-file value="merge_braking.net.xml"/>
        <output.street-names value="false"/>
    </output>

    <junctions>
        <no-turnarounds value="true"/>
    </junctions>

</netconvertConfiguration>
-->

<net version="1.20" junctionCornerDetail="5" limitTurnSpeed="5.50" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/net_file.xsd">

    <location netOffset="0.00,60.00" convBoundary="0.00,0.00,1200.00,60.00" origBoundary="0.00,-60.00,1200.00,0.00" projParameter="!"/>

    <edge id=":m1_0" function="internal">
        <lane id=":m1_0_0" index="0" speed="25.00" length="3.31" shape="366.53,51.67 367.50,51.86 368.16,51.96 368.83,51.99 369.82,52.00"/>
    </edge>
    <edge id=":m1_1" function="internal">
        <lane id=":m1_1_0" index="0" speed="27.78" length="3.32" shape="366.50,55.20 369.82,55.20"/>
        <lane id=":m1_1_1" index="1" speed="27.78" length="3.32" shape="366.50,58.40 369.82,58.40"/>
    </edge>
    <edge id=":m2_0" function="internal">
        <lane id=":m2_0_0" index="0" speed="27.78" length="8.00" shape="596.00,55.20 604.00,55.20"/>
        <lane id=":m2_0_1" index="1" speed="27.78" length="8.00" shape="596.00,58.40 604.00,58.40"/>
    </edge>

    <edge id="main_in" from="m0" to="m1" priority="-1">
        <lane id="main_in_0" index="0" speed="27.78" length="366.50" shape="0.00,55.20 366.50,55.20"/>
        <lane id="main_in_1" index="1" speed="27.78" length="366.50" shape="0.00,58.40 366.50,58.40"/>
    </edge>
    <edge id="main_out" from="m2" to="m3" priority="-1">
        <lane id="main_out_0" index="0" speed="27.78" length="596.00" shape="604.00,55.20 1200.00,55.20"/>
        <lane id="main_out_1" index="1" speed="27.78" length="596.00" shape="604.00,58.40 1200.00,58.40"/>
    </edge>
    <edge id="merge" from="m1" to="m2" priority="-1">
        <lane id="merge_0" index="0" speed="27.78" length="226.18" acceleration="1" shape="369.82,52.00 596.00,52.00"/>
        <lane id="merge_1" index="1" speed="27.78" length="226.18" shape="369.82,55.20 596.00,55.20"/>
        <lane id="merge_2" index="2" speed="27.78" length="226.18" shape="369.82,58.40 596.00,58.40"/>
    </edge>
    <edge id="ramp" from="r0" to="m1" priority="-1">
        <lane id="ramp_0" index="0" speed="22.22" length="271.49" shape="100.31,-1.57 366.53,51.67"/>
    </edge>

    <junction id="m0" type="dead_end" x="0.00" y="60.00" incLanes="" intLanes="" shape="0.00,60.00 0.00,53.60"/>
    <junction id="m1" type="priority" x="400.00" y="60.00" incLanes="ramp_0 main_in_0 main_in_1" intLanes=":m1_0_0 :m1_1_0 :m1_1_1" shape="369.82,60.00 369.82,50.40 368.71,50.39 368.32,50.36 367.94,50.31 367.47,50.23 366.85,50.11 366.22,53.24 366.50,53.60 366.50,60.00">
        <request index="0" response="000" foes="000" cont="0"/>
        <request index="1" response="000" foes="000" cont="0"/>
        <request index="2" response="000" foes="000" cont="0"/>
    </junction>
    <junction id="m2" type="priority" x="600.00" y="60.00" incLanes="merge_0 merge_1 merge_2" intLanes=":m2_0_0 :m2_0_1" shape="604.00,60.00 604.00,53.60 600.97,52.77 599.03,51.23 597.79,50.64 596.00,50.40 596.00,60.00">
        <request index="0" response="00" foes="00" cont="0"/>
        <request index="1" response="00" foes="00" cont="0"/>
    </junction>
    <junction id="m3" type="dead_end" x="1200.00" y="60.00" incLanes="main_out_0 main_out_1" intLanes="" shape="1200.00,53.60 1200.00,60.00"/>
    <junction id="r0" type="dead_end" x="100.00" y="0.00" incLanes="" intLanes="" shape="100.00,0.00 100.63,-3.14"/>

    <connection from="main_in" to="merge" fromLane="0" toLane="1" via=":m1_1_0" dir="s" state="M"/>
    <connection from="main_in" to="merge" fromLane="1" toLane="2" via=":m1_1_1" dir="s" state="M"/>
    <connection from="merge" to="main_out" fromLane="1" toLane="0" via=":m2_0_0" dir="s" state="M"/>
    <connection from="merge" to="main_out" fromLane="2" toLane="1" via=":m2_0_1" dir="s" state="M"/>
    <connection from="ramp" to="merge" fromLane="0" toLane="0" via=":m1_0_0" dir="s" state="M"/>

    <connection from=":m1_0" to="merge" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":m1_1" to="merge" fromLane="0" toLane="1" dir="s" state="M"/>
    <connection from=":m1_1" to="merge" fromLane="1" toLane="2" dir="s" state="M"/>
    <connection from=":m2_0" to="main_out" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":m2_0" to="main_out" fromLane="1" toLane="1" dir="s" state="M"/>

</net>
