"""Presentation shared by the report's figures and the GUI's markers (a leaf module: it imports
nothing of the package): one colour per method, the same everywhere."""

from __future__ import annotations


def method_colours(methods: list[str]) -> dict[str, tuple]:
    """One RGBA colour (0-1 floats) per method, in the given (the run's) method order:
    matplotlib's tab10, or tab20 beyond ten methods."""
    from matplotlib import colormaps

    cmap = colormaps["tab10" if len(methods) <= 10 else "tab20"]
    return {m: cmap(i % cmap.N) for i, m in enumerate(methods)}
