<?xml version="1.0" encoding="UTF-8"?>
<edges>
    <edge id="road" from="start" to="drop" numLanes="2" speed="33.33"/>
    <edge id="narrow" from="drop" to="end" numLanes="1" speed="33.33"/>
</edges>
