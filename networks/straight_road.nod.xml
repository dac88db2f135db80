<?xml version="1.0" encoding="UTF-8"?>
<!-- straight_road: a straight single-lane road, 5 km (the controlled platoons: Plexe's cases). -->
<nodes>
    <node id="s0" x="0" y="0"/>
    <node id="s1" x="5000" y="0"/>
</nodes>
