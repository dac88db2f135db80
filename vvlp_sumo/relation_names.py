"""The traffic relations' names and codes: the vocabulary of the relations table's ``relation``
column (docs/schema.md), which tables and reports read without the rules that find them
(:mod:`vvlp_sumo.relations`, with its compiled pass and spatial search)."""

RELATIONS = ("leader", "follower", "adjacent", "oncoming", "crossing")
LEADER, FOLLOWER, ADJACENT, ONCOMING, CROSSING = range(5)
