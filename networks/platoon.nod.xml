<?xml version="1.0" encoding="UTF-8"?>
<!-- platoon: a single-lane road with a gentle curve; the speed limit drops from 30 to 20 m/s. -->
<nodes>
    <node id="p0" x="0" y="0"/>
    <node id="p1" x="700" y="0"/>
    <node id="p2" x="1300" y="150"/>
    <node id="p3" x="2200" y="150"/>
</nodes>
