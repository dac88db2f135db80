<?xml version="1.0" encoding="UTF-8"?>
<edges>
    <edge id="road" from="A" to="B" numLanes="1" speed="30.0"/>
</edges>
