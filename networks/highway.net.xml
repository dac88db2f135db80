<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-14T17:31:15.126051+00:00 by Eclipse SUMO netconvert 1.28.0
<netconvertConfiguration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/netconvertConfiguration.xsd">

    <input>
        <node-files value="highway.nod.xml"/>
        <edge-files value="highway.edg.xml"/>
    </input>

    <output>
        <output-file value="highway.net.xml"/>
        <output.street-names value="false"/>
    </output>

    <junctions>
        <no-turnarounds value="true"/>
    </junctions>

</netconvertConfiguration>
-->

<net version="1.20" junctionCornerDetail="5" limitTurnSpeed="5.50" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/net_file.xsd">

    <location netOffset="0.00,80.00" convBoundary="0.00,0.00,6000.00,80.00" origBoundary="0.00,-80.00,6000.00,0.00" projParameter="!"/>

    <edge id=":h1_0" function="internal">
        <lane id=":h1_0_0" index="0" speed="29.16" length="3.41" shape="962.56,68.36 963.54,68.61 964.22,68.74 964.91,68.79 965.92,68.80"/>
    </edge>
    <edge id=":h1_1" function="internal">
        <lane id=":h1_1_0" index="0" speed="33.33" length="3.42" shape="962.50,72.00 965.92,72.00"/>
        <lane id=":h1_1_1" index="1" speed="33.33" length="3.42" shape="962.50,75.20 965.92,75.20"/>
        <lane id=":h1_1_2" index="2" speed="33.33" length="3.42" shape="962.50,78.40 965.92,78.40"/>
    </edge>
    <edge id=":h2_0" function="internal">
        <lane id=":h2_0_0" index="0" speed="33.33" length="8.00" shape="1246.00,72.00 1254.00,72.00"/>
        <lane id=":h2_0_1" index="1" speed="33.33" length="8.00" shape="1246.00,75.20 1254.00,75.20"/>
        <lane id=":h2_0_2" index="2" speed="33.33" length="8.00" shape="1246.00,78.40 1254.00,78.40"/>
    </edge>
    <edge id=":h3_0" function="internal">
        <lane id=":h3_0_0" index="0" speed="29.16" length="3.41" shape="3962.56,68.36 3963.54,68.61 3964.22,68.74 3964.91,68.79 3965.92,68.80"/>
    </edge>
    <edge id=":h3_1" function="internal">
        <lane id=":h3_1_0" index="0" speed="33.33" length="3.42" shape="3962.50,72.00 3965.92,72.00"/>
        <lane id=":h3_1_1" index="1" speed="33.33" length="3.42" shape="3962.50,75.20 3965.92,75.20"/>
        <lane id=":h3_1_2" index="2" speed="33.33" length="3.42" shape="3962.50,78.40 3965.92,78.40"/>
    </edge>
    <edge id=":h4_0" function="internal">
        <lane id=":h4_0_0" index="0" speed="33.33" length="8.00" shape="4246.00,72.00 4254.00,72.00"/>
        <lane id=":h4_0_1" index="1" speed="33.33" length="8.00" shape="4246.00,75.20 4254.00,75.20"/>
        <lane id=":h4_0_2" index="2" speed="33.33" length="8.00" shape="4246.00,78.40 4254.00,78.40"/>
    </edge>

    <edge id="hw_in" from="h0" to="h1" priority="-1">
        <lane id="hw_in_0" index="0" speed="33.33" length="962.50" shape="0.00,72.00 962.50,72.00"/>
        <lane id="hw_in_1" index="1" speed="33.33" length="962.50" shape="0.00,75.20 962.50,75.20"/>
        <lane id="hw_in_2" index="2" speed="33.33" length="962.50" shape="0.00,78.40 962.50,78.40"/>
    </edge>
    <edge id="hw_merge" from="h1" to="h2" priority="-1">
        <lane id="hw_merge_0" index="0" speed="33.33" length="280.08" acceleration="1" shape="965.92,68.80 1246.00,68.80"/>
        <lane id="hw_merge_1" index="1" speed="33.33" length="280.08" shape="965.92,72.00 1246.00,72.00"/>
        <lane id="hw_merge_2" index="2" speed="33.33" length="280.08" shape="965.92,75.20 1246.00,75.20"/>
        <lane id="hw_merge_3" index="3" speed="33.33" length="280.08" shape="965.92,78.40 1246.00,78.40"/>
    </edge>
    <edge id="hw_merge2" from="h3" to="h4" priority="-1">
        <lane id="hw_merge2_0" index="0" speed="33.33" length="280.08" acceleration="1" shape="3965.92,68.80 4246.00,68.80"/>
        <lane id="hw_merge2_1" index="1" speed="33.33" length="280.08" shape="3965.92,72.00 4246.00,72.00"/>
        <lane id="hw_merge2_2" index="2" speed="33.33" length="280.08" shape="3965.92,75.20 4246.00,75.20"/>
        <lane id="hw_merge2_3" index="3" speed="33.33" length="280.08" shape="3965.92,78.40 4246.00,78.40"/>
    </edge>
    <edge id="hw_mid" from="h2" to="h3" priority="-1">
        <lane id="hw_mid_0" index="0" speed="33.33" length="2708.50" shape="1254.00,72.00 3962.50,72.00"/>
        <lane id="hw_mid_1" index="1" speed="33.33" length="2708.50" shape="1254.00,75.20 3962.50,75.20"/>
        <lane id="hw_mid_2" index="2" speed="33.33" length="2708.50" shape="1254.00,78.40 3962.50,78.40"/>
    </edge>
    <edge id="hw_out" from="h4" to="h5" priority="-1">
        <lane id="hw_out_0" index="0" speed="33.33" length="1746.00" shape="4254.00,72.00 6000.00,72.00"/>
        <lane id="hw_out_1" index="1" speed="33.33" length="1746.00" shape="4254.00,75.20 6000.00,75.20"/>
        <lane id="hw_out_2" index="2" speed="33.33" length="1746.00" shape="4254.00,78.40 6000.00,78.40"/>
    </edge>
    <edge id="onramp" from="hr" to="h1" priority="-1">
        <lane id="onramp_0" index="0" speed="25.00" length="271.31" shape="700.41,-1.55 962.56,68.36"/>
    </edge>
    <edge id="onramp2" from="hr2" to="h3" priority="-1">
        <lane id="onramp2_0" index="0" speed="25.00" length="271.31" shape="3700.41,-1.55 3962.56,68.36"/>
    </edge>

    <junction id="h0" type="dead_end" x="0.00" y="80.00" incLanes="" intLanes="" shape="0.00,80.00 0.00,70.40"/>
    <junction id="h1" type="priority" x="1000.00" y="80.00" incLanes="onramp_0 hw_in_0 hw_in_1 hw_in_2" intLanes=":h1_0_0 :h1_1_0 :h1_1_1 :h1_1_2" shape="965.92,80.00 965.92,67.20 964.81,67.18 964.43,67.15 964.04,67.08 963.58,66.98 962.97,66.81 962.15,69.91 962.50,70.40 962.50,80.00">
        <request index="0" response="0000" foes="0000" cont="0"/>
        <request index="1" response="0000" foes="0000" cont="0"/>
        <request index="2" response="0000" foes="0000" cont="0"/>
        <request index="3" response="0000" foes="0000" cont="0"/>
    </junction>
    <junction id="h2" type="priority" x="1250.00" y="80.00" incLanes="hw_merge_0 hw_merge_1 hw_merge_2 hw_merge_3" intLanes=":h2_0_0 :h2_0_1 :h2_0_2" shape="1254.00,80.00 1254.00,70.40 1250.97,69.57 1249.03,68.03 1247.79,67.44 1246.00,67.20 1246.00,80.00">
        <request index="0" response="000" foes="000" cont="0"/>
        <request index="1" response="000" foes="000" cont="0"/>
        <request index="2" response="000" foes="000" cont="0"/>
    </junction>
    <junction id="h3" type="priority" x="4000.00" y="80.00" incLanes="onramp2_0 hw_mid_0 hw_mid_1 hw_mid_2" intLanes=":h3_0_0 :h3_1_0 :h3_1_1 :h3_1_2" shape="3965.92,80.00 3965.92,67.20 3964.81,67.18 3964.43,67.15 3964.04,67.08 3963.58,66.98 3962.97,66.81 3962.15,69.91 3962.50,70.40 3962.50,80.00">
        <request index="0" response="0000" foes="0000" cont="0"/>
        <request index="1" response="0000" foes="0000" cont="0"/>
        <request index="2" response="0000" foes="0000" cont="0"/>
        <request index="3" response="0000" foes="0000" cont="0"/>
    </junction>
    <junction id="h4" type="priority" x="4250.00" y="80.00" incLanes="hw_merge2_0 hw_merge2_1 hw_merge2_2 hw_merge2_3" intLanes=":h4_0_0 :h4_0_1 :h4_0_2" shape="4254.00,80.00 4254.00,70.40 4250.97,69.57 4249.03,68.03 4247.79,67.44 4246.00,67.20 4246.00,80.00">
        <request index="0" response="000" foes="000" cont="0"/>
        <request index="1" response="000" foes="000" cont="0"/>
        <request index="2" response="000" foes="000" cont="0"/>
    </junction>
    <junction id="h5" type="dead_end" x="6000.00" y="80.00" incLanes="hw_out_0 hw_out_1 hw_out_2" intLanes="" shape="6000.00,70.40 6000.00,80.00"/>
    <junction id="hr" type="dead_end" x="700.00" y="0.00" incLanes="" intLanes="" shape="700.00,-0.00 700.82,-3.09"/>
    <junction id="hr2" type="dead_end" x="3700.00" y="0.00" incLanes="" intLanes="" shape="3700.00,-0.00 3700.82,-3.09"/>

    <connection from="hw_in" to="hw_merge" fromLane="0" toLane="1" via=":h1_1_0" dir="s" state="M"/>
    <connection from="hw_in" to="hw_merge" fromLane="1" toLane="2" via=":h1_1_1" dir="s" state="M"/>
    <connection from="hw_in" to="hw_merge" fromLane="2" toLane="3" via=":h1_1_2" dir="s" state="M"/>
    <connection from="hw_merge" to="hw_mid" fromLane="1" toLane="0" via=":h2_0_0" dir="s" state="M"/>
    <connection from="hw_merge" to="hw_mid" fromLane="2" toLane="1" via=":h2_0_1" dir="s" state="M"/>
    <connection from="hw_merge" to="hw_mid" fromLane="3" toLane="2" via=":h2_0_2" dir="s" state="M"/>
    <connection from="hw_merge2" to="hw_out" fromLane="1" toLane="0" via=":h4_0_0" dir="s" state="M"/>
    <connection from="hw_merge2" to="hw_out" fromLane="2" toLane="1" via=":h4_0_1" dir="s" state="M"/>
    <connection from="hw_merge2" to="hw_out" fromLane="3" toLane="2" via=":h4_0_2" dir="s" state="M"/>
    <connection from="hw_mid" to="hw_merge2" fromLane="0" toLane="1" via=":h3_1_0" dir="s" state="M"/>
    <connection from="hw_mid" to="hw_merge2" fromLane="1" toLane="2" via=":h3_1_1" dir="s" state="M"/>
    <connection from="hw_mid" to="hw_merge2" fromLane="2" toLane="3" via=":h3_1_2" dir="s" state="M"/>
    <connection from="onramp" to="hw_merge" fromLane="0" toLane="0" via=":h1_0_0" dir="s" state="M"/>
    <connection from="onramp2" to="hw_merge2" fromLane="0" toLane="0" via=":h3_0_0" dir="s" state="M"/>

    <connection from=":h1_0" to="hw_merge" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":h1_1" to="hw_merge" fromLane="0" toLane="1" dir="s" state="M"/>
    <connection from=":h1_1" to="hw_merge" fromLane="1" toLane="2" dir="s" state="M"/>
    <connection from=":h1_1" to="hw_merge" fromLane="2" toLane="3" dir="s" state="M"/>
    <connection from=":h2_0" to="hw_mid" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":h2_0" to="hw_mid" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":h2_0" to="hw_mid" fromLane="2" toLane="2" dir="s" state="M"/>
    <connection from=":h3_0" to="hw_merge2" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":h3_1" to="hw_merge2" fromLane="0" toLane="1" dir="s" state="M"/>
    <connection from=":h3_1" to="hw_merge2" fromLane="1" toLane="2" dir="s" state="M"/>
    <connection from=":h3_1" to="hw_merge2" fromLane="2" toLane="3" dir="s" state="M"/>
    <connection from=":h4_0" to="hw_out" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":h4_0" to="hw_out" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":h4_0" to="hw_out" fromLane="2" toLane="2" dir="s" state="M"/>

</net>
