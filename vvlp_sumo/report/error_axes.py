"""Styling shared by the experiments' error figures."""

from __future__ import annotations

from ..metrics import CM_LEVEL_M

#: the cm-level line's look in the experiments' figures: black dashed, a colour no condition uses
CM_LINE = {"color": "black", "ls": (0, (6, 3)), "lw": 0.9, "label": f"{CM_LEVEL_M * 100:.0f} cm (cm-level)"}


def mark_cm_level(axes) -> None:
    """The 10 cm line (the survey's cm-level criterion, black dashed, in the legend) and a log
    grid on each axis."""
    for ax in axes:
        ax.axhline(CM_LEVEL_M, **CM_LINE)
        ax.grid(True, which="both", alpha=0.3)
