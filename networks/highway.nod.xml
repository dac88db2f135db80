<?xml version="1.0" encoding="UTF-8"?>
<!-- highway: a 3-lane highway, 3 km; an on-ramp joins at x = 1000 m as a 250 m acceleration lane. -->
<nodes>
    <node id="h0" x="0" y="0"/>
    <node id="h1" x="1000" y="0"/>
    <node id="h2" x="1250" y="0"/>
    <node id="h3" x="3000" y="0"/>
    <node id="hr" x="700" y="-80"/>
</nodes>
