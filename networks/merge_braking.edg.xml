<?xml version="1.0" encoding="UTF-8"?>
<edges>
    <edge id="main_in" from="m0" to="m1" numLanes="2" speed="27.78"/>
    <edge id="ramp" from="r0" to="m1" numLanes="1" speed="22.22"/>
    <edge id="merge" from="m1" to="m2" numLanes="3" speed="27.78"/>
    <edge id="main_out" from="m2" to="m3" numLanes="2" speed="27.78"/>
</edges>
