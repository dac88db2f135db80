<?xml version="1.0" encoding="UTF-8"?>
<!-- lane_change: a straight 2-lane road whose right lane ends at x = 600 m (plain source). -->
<nodes>
    <node id="start" x="0" y="0"/>
    <node id="drop" x="600" y="0"/>
    <node id="end" x="1200" y="0"/>
</nodes>
