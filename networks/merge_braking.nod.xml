<?xml version="1.0" encoding="UTF-8"?>
<!-- merge_braking: a 2-lane main road; an on-ramp joins from the right at x = 400 m as an
     acceleration lane that ends at x = 600 m. -->
<nodes>
    <node id="m0" x="0" y="0"/>
    <node id="m1" x="400" y="0"/>
    <node id="m2" x="600" y="0"/>
    <node id="m3" x="1200" y="0"/>
    <node id="r0" x="100" y="-60"/>
</nodes>
