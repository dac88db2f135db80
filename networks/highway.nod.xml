<?xml version="1.0" encoding="UTF-8"?>
<!-- highway: a 3-lane highway, 6 km; on-ramps join at x = 1000 m and x = 4000 m, each as a 250 m
     acceleration lane. -->
<nodes>
    <node id="h0" x="0" y="0"/>
    <node id="h1" x="1000" y="0"/>
    <node id="h2" x="1250" y="0"/>
    <node id="h3" x="4000" y="0"/>
    <node id="h4" x="4250" y="0"/>
    <node id="h5" x="6000" y="0"/>
    <node id="hr" x="700" y="-80"/>
    <node id="hr2" x="3700" y="-80"/>
</nodes>
