"""Position estimators: the survey's seven vehicular VLP methods (Tables III/IV, Section III-C).

Each estimates target TX 1's position (x_1, y_1) in the ego's receiver-face frame from the
measurements of one face pair (:class:`~.base.PairMeasurements`), vectorised over pairs, and
gives NaN plus a reason code where it cannot. Registry ``METHODS``, name -> estimator:

* ``direct_bearing`` - classical fix, direct bearing (triangulation); Soner & Coleri, IEEE TVT.
* ``direct_range`` - classical fix, direct range (trilateration); Bechadergue et al.
* ``differential_bearing`` - classical fix, differential bearing; Soner & Coleri, tech. report.
* ``differential_range`` - classical fix, differential range; Roberts et al. (PDOA).
* ``running_bearing`` - running fix, direct bearing; Soner & Coleri, IEEE PIMRC.
* ``running_range`` - running fix, direct range; Soner & Coleri, tech. report.
* ``hybrid`` - the survey's new method: x from direct bearing, y from direct range (Sec. III-C).

Beyond the survey (ours, clearly not the paper's):

* ``fused`` - maximum-likelihood fusion of every available bearing and range of both TXs at
  both RXs, which also estimates the target's relative heading (:mod:`.fused`).
* ``<method>_tracked`` (e.g. ``hybrid_tracked``, ``fused_tracked``) - a method's fixes through a
  constant-velocity Kalman filter per pair (:mod:`.tracking`).

Every estimator also gives its Cramer-Rao bound (``crlb_xy_m2``) from the predicted
measurement variances (Fisher information of the two measurements it uses; helpers in
:mod:`.jacobians`). A method of one's own joins the registry with :func:`register_method`, or,
from a package of one's own, through the entry-point group :data:`ENTRY_POINT_GROUP`
(``[project.entry-points."vvlp_sumo.methods"] my_method = "my_package:MyMethod"``, an
:class:`Estimator` subclass or instance): found on first use by name, so ``run --methods``,
TOML files, studies and ``resume`` reach it (docs/positioning.md).
"""

from ..errors import VvlpError
from .base import Estimator, Fix, PairMeasurements
from .classical_differential import DifferentialBearing, DifferentialRange
from .classical_direct import DirectBearing, DirectRange, Hybrid
from .fused import Fused
from .running import RunningBearing, RunningRange
from .tracking import TRACKED_SUFFIX, Tracked

METHODS: dict[str, Estimator] = {
    e.name: e
    for e in (
        DirectBearing(),
        DirectRange(),
        DifferentialBearing(),
        DifferentialRange(),
        RunningBearing(),
        RunningRange(),
        Hybrid(),
        Fused(),
    )
}
#: The built-in methods, what ``all`` means (methods of one's own are named, not implied).
BUILTIN_METHODS = tuple(METHODS)
#: Where installed packages register methods of their own (importlib.metadata entry points).
ENTRY_POINT_GROUP = "vvlp_sumo.methods"
#: The survey's seven methods (Table III and Section III-C), in the survey's order.
SURVEY_METHODS = (
    "direct_bearing",
    "direct_range",
    "differential_bearing",
    "differential_range",
    "running_bearing",
    "running_range",
    "hybrid",
)


def register_method(estimator: Estimator) -> Estimator:
    """Add a method of one's own to the registry (then usable by name everywhere: ``run
    --methods``, the replay, reports). It must subclass :class:`Estimator` with a unique
    ``name`` and implement ``estimate`` and ``crlb_xy_m2`` (helpers: :mod:`.jacobians`)."""
    name = getattr(estimator, "name", "")
    if not isinstance(estimator, Estimator) or not name:
        raise VvlpError(f"register_method: expected an Estimator instance with a name, got {estimator!r}")
    if name in METHODS or name.endswith(TRACKED_SUFFIX) or name == "all":
        raise VvlpError(f"register_method: the name {name!r} is taken (or reserved)")
    for attr in ("estimate", "crlb_xy_m2"):
        if getattr(type(estimator), attr) is getattr(Estimator, attr):
            raise VvlpError(f"register_method: {name} does not implement {attr}")
    METHODS[name] = estimator
    return estimator


def _load_entry_point(name: str) -> bool:
    """Register the method ``name`` from an installed package's entry point
    (:data:`ENTRY_POINT_GROUP`), if one declares it; whether it did."""
    from importlib.metadata import entry_points

    found = [ep for ep in entry_points(group=ENTRY_POINT_GROUP) if ep.name == name]
    if not found:
        return False
    ep = found[0]
    try:
        obj = ep.load()
    except Exception as exc:  # the package's own failure: one line naming it
        raise VvlpError(f"method {name}: entry point {ep.value} ({ENTRY_POINT_GROUP}) failed to load: {exc}") from None
    estimator = obj() if isinstance(obj, type) else obj
    if getattr(estimator, "name", None) != name:
        raise VvlpError(
            f"method {name}: entry point {ep.value} gives a method named {getattr(estimator, 'name', None)!r}"
        )
    register_method(estimator)
    return True


def installed_methods() -> list[str]:
    """Names of the methods installed packages declare (:data:`ENTRY_POINT_GROUP`), not loaded."""
    from importlib.metadata import entry_points

    return sorted({ep.name for ep in entry_points(group=ENTRY_POINT_GROUP)})


def get_methods(names) -> list:
    """Estimators by name ("all" for the built-in instant methods, :data:`BUILTIN_METHODS`;
    ``<method>_tracked`` for a method through the per-pair tracker, :class:`.tracking.Tracked`;
    a method of an installed package by its entry point's name); unknown names are a one-line
    error."""
    if names in ("all", None):
        return [METHODS[n] for n in BUILTIN_METHODS]
    if isinstance(names, str):
        names = [n.strip() for n in names.split(",")]
    out, unknown = [], []
    for n in names:
        base = n[: -len(TRACKED_SUFFIX)] if n.endswith(TRACKED_SUFFIX) else n
        if n != "all" and base not in METHODS:
            _load_entry_point(base)
        if n == "all":
            out += [METHODS[b] for b in BUILTIN_METHODS if METHODS[b] not in out]
        elif n in METHODS:
            out.append(METHODS[n])
        elif n.endswith(TRACKED_SUFFIX) and n[: -len(TRACKED_SUFFIX)] in METHODS:
            out.append(Tracked(METHODS[n[: -len(TRACKED_SUFFIX)]]))
        else:
            unknown.append(n)
    if unknown:
        known = list(METHODS) + [m for m in installed_methods() if m not in METHODS]
        raise VvlpError(
            f"unknown method(s) {', '.join(unknown)}; expected {', '.join(known)}, all, or <method>{TRACKED_SUFFIX}"
        )
    return out


__all__ = [
    "BUILTIN_METHODS",
    "ENTRY_POINT_GROUP",
    "METHODS",
    "SURVEY_METHODS",
    "get_methods",
    "register_method",
    "Estimator",
    "Fix",
    "PairMeasurements",
    "Tracked",
]
