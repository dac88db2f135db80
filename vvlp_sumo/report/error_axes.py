"""Styling shared by the experiments' error figures."""

from __future__ import annotations

from ..metrics import CM_LEVEL_M


def mark_cm_level(axes) -> None:
    """The 10 cm line (the survey's cm-level criterion, orange) and a log grid on each axis."""
    for ax in axes:
        ax.axhline(CM_LEVEL_M, color="orange", lw=1)
        ax.grid(True, which="both", alpha=0.3)
