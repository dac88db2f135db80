<?xml version="1.0" encoding="UTF-8"?>
<edges>
    <edge id="straight" from="s0" to="s1" numLanes="1" speed="40"/>
</edges>
