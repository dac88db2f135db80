<?xml version="1.0" encoding="UTF-8"?>
<!-- A straight one-lane road, 2 km long: the constructed platoon of tests/test_availability.py -->
<nodes>
    <node id="A" x="0.0" y="0.0"/>
    <node id="B" x="2000.0" y="0.0"/>
</nodes>
