"""The survey's evaluation scenarios as runnable experiments (``vvlp-sumo paper ESn``).

* :mod:`.es1` - ES1, auto-digital versus DFT range on a 1-20 m straight track.
"""
