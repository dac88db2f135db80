<?xml version="1.0" encoding="UTF-8"?>
<edges>
    <edge id="hw_in" from="h0" to="h1" numLanes="3" speed="33.33"/>
    <edge id="onramp" from="hr" to="h1" numLanes="1" speed="25"/>
    <edge id="hw_merge" from="h1" to="h2" numLanes="4" speed="33.33"/>
    <edge id="hw_mid" from="h2" to="h3" numLanes="3" speed="33.33"/>
    <edge id="onramp2" from="hr2" to="h3" numLanes="1" speed="25"/>
    <edge id="hw_merge2" from="h3" to="h4" numLanes="4" speed="33.33"/>
    <edge id="hw_out" from="h4" to="h5" numLanes="3" speed="33.33"/>
</edges>
