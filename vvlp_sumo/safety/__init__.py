"""Collision warnings: surrogate safety measures (TTC, DRAC, MDRAC, time gap) from the truth and
from each method's fixes (:mod:`.measures`, :mod:`.run_safety`), warning episodes and their
missed and false warnings (:mod:`.episodes`); docs/warnings.md."""
