"""SUMO co-simulation: libsumo runner (:mod:`.runner`), the per-instant VLP plugin
(:mod:`.plugin`), pose history (:mod:`.history`) and the shipped scenarios (:mod:`.scenarios`).
Only this package (and interaction_import) touches SUMO."""
