<?xml version="1.0" encoding="UTF-8"?>
<edges>
    <edge id="fast" from="p0" to="p1" numLanes="1" speed="30"/>
    <edge id="curve" from="p1" to="p2" numLanes="1" speed="30" shape="700,0 1000,20 1300,150"/>
    <edge id="slow" from="p2" to="p3" numLanes="1" speed="20"/>
</edges>
