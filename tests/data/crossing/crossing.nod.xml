<nodes>
<!-- Two one-lane roads crossing at a priority junction (WC-CE the main road): the crossing-traffic collision of tests/test_warnings.py. Rebuild: netconvert -n crossing.nod.xml -e crossing.edg.xml -o crossing.net.xml --no-turnarounds true -->
    <node id="W" x="-150" y="0" type="priority"/>
    <node id="E" x="150" y="0" type="priority"/>
    <node id="S" x="0" y="-150" type="priority"/>
    <node id="N" x="0" y="150" type="priority"/>
    <node id="C" x="0" y="0" type="priority"/>
</nodes>
