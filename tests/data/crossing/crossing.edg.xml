<edges>
    <edge id="WC" from="W" to="C" priority="2" numLanes="1" speed="13.89"/>
    <edge id="CE" from="C" to="E" priority="2" numLanes="1" speed="13.89"/>
    <edge id="SC" from="S" to="C" priority="1" numLanes="1" speed="13.89"/>
    <edge id="CN" from="C" to="N" priority="1" numLanes="1" speed="13.89"/>
</edges>
