r"""Model elements: small building blocks composed into damper models.

Every element declares its parameters (name, SI unit, bounds, meaning) and how it fills the
slots of the compiled kernel (:mod:`dampfit.models.kernel`).  Elements come in roles:

============  ===========================================================================
role          meaning
============  ===========================================================================
series        the spring between the driven end and the piston (at most one)
play          free play in the joints, in series with the spring
mass          internal mass at the piston node (2-DOF model of the iFSD paper)
law           the dashpot force-velocity law (exactly one)
parallel      forces at the piston node in parallel with the dashpot (friction, gas, k_c)
valve         states that scale the dashpot law (FSD by-pass, position by-pass)
thermal       temperature dependence of the law, and an optional lumped thermal mass
actuator      a commanded force in parallel at the damper's ends (models.actuator)
measurement   bench-level terms of the measurement chain (not part of the damper)
============  ===========================================================================

New elements register themselves with :func:`register_element`; see docs/development.md ("A model
element").
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from collections.abc import Callable, Mapping

import numpy as np

from dampfit.models import kernel as K
from dampfit.models import laws
from dampfit.models.params import ModelError, Param

INF = float("inf")


@dataclass
class KernelSpec:
    """Everything the kernel needs, filled in by the elements of a model."""

    p: np.ndarray = field(default_factory=lambda: np.zeros(K.NP))
    law_type: int = -1
    law_params: np.ndarray | None = None
    law_min_slope: float = INF  # smallest slope of the law over 0 <= |v| <= 1 m/s, N s/m
    min_scale: float = 1.0      # smallest factor the valves can apply to the law
    rigid: bool = True
    # the actuator (models.actuator, applied after the passive kernel): F_max [N], its time
    # constant [s], its stroke limit [m]; has_actuator False: none
    has_actuator: bool = False
    act_f_max: float = 0.0
    act_tau: float = 0.0
    act_stroke: float = 0.0
    # measurement chain
    moving_mass: float = 0.0
    offset: float = 0.0
    delay: float = 0.0

    def __post_init__(self) -> None:
        self.p[K.P_VEPS] = 1e-3
        self.p[K.P_TAUV] = 0.03
        self.p[K.P_VREV] = 1e-3
        self.p[K.P_XW] = 2e-3
        self.p[K.P_TREF] = 293.15
        self.p[K.P_TAMB] = 293.15
        self.p[K.P_CTH] = 1.0


Getter = Callable[[str], float]


class Element:
    """Base class.  ``params`` holds canonical parameter definitions; a model may rename them
    (``names`` maps canonical -> public name) to avoid clashes or follow a paper's notation,
    set their defaults, and free some that the element holds by default (``free``: canonical
    names a fitter may move in this model)."""

    name: str = ""
    role: str = ""
    params: tuple[Param, ...] = ()
    doc: str = ""
    replaces: tuple[str, ...] = ()  # element names this one supersedes when composed

    def __init__(self, names: Mapping[str, str] | None = None, free=(), **defaults: float) -> None:
        self.names = {p.name: p.name for p in self.params}
        self.free = frozenset(free)
        unknown = self.free - set(self.names)
        if unknown:
            raise ModelError(f"element {self.name} has no parameter {sorted(unknown)[0]!r}")
        for canon, public in (names or {}).items():
            if canon not in self.names:
                raise ModelError(f"element {self.name} has no parameter {canon!r}")
            self.names[canon] = public
        self.defaults = dict(defaults)
        for k in self.defaults:
            if k not in self.names:
                raise ModelError(f"element {self.name} has no parameter {k!r}")

    def public_params(self) -> list[Param]:
        """The element's parameters under their public names, with the model's defaults.

        Returns
        -------
        list of Param
            One per canonical parameter, renamed by ``names``, with ``defaults`` applied and
            those in ``free`` varied.
        """
        out = []
        for p in self.params:
            q = p.renamed(self.names[p.name])
            if p.name in self.defaults:
                q = q.with_value(self.defaults[p.name])
            if p.name in self.free:
                q = replace(q, vary=True)
            out.append(q)
        return out

    def apply(self, spec: KernelSpec, g: Getter) -> None:  # pragma: no cover - interface
        """Write the element's values into the kernel slots of ``spec`` (each element has its own).

        Parameters
        ----------
        spec : KernelSpec
            The kernel specification being filled (changed in place).
        g : callable
            ``g(canonical_name) -> float``: the element's parameter values (SI).
        """
        raise NotImplementedError

    def describe(self) -> str:
        """One-line description of the element (its ``doc``).

        Returns
        -------
        str
        """
        return self.doc


_ELEMENTS: dict[str, type[Element]] = {}


def register_element(cls: type[Element]) -> type[Element]:
    """Class decorator: register an element class under its ``name``.

    Parameters
    ----------
    cls : type of Element
        The element class; its ``name`` must be non-empty and new.

    Returns
    -------
    type of Element
        ``cls`` itself, so that it can be used as a decorator.

    Raises
    ------
    ModelError
        If the name is empty or taken.
    """
    if not cls.name or cls.name in _ELEMENTS:
        raise ModelError(f"element name {cls.name!r} empty or registered twice")
    _ELEMENTS[cls.name] = cls
    return cls


def element_class(name: str) -> type[Element]:
    """The element class registered under a name.

    Parameters
    ----------
    name : str
        Registry name (``"friction"``).

    Returns
    -------
    type of Element

    Raises
    ------
    ModelError
        For an unknown name, listing the known elements.
    """
    try:
        return _ELEMENTS[name]
    except KeyError:
        raise ModelError(
            f"unknown model element {name!r}; known elements: {', '.join(sorted(_ELEMENTS))}"
        ) from None


def element_names() -> list[str]:
    """Registry names of all elements, sorted.

    Returns
    -------
    list of str
    """
    return sorted(_ELEMENTS)


# ---------------------------------------------------------------------------------------------
# series path
# ---------------------------------------------------------------------------------------------
@register_element
class SeriesStiffness(Element):
    r"""Series stiffness :math:`F = k_s (x - x_d)`: rod, oil compressibility and end bushings."""

    name = "series_stiffness"
    role = "series"
    doc = "spring in series with the dashpot, F = k_s (x - x_d)"
    params = (Param("k_s", "N/m", 10e6, 1e4, 1e10, doc="series stiffness (bushings + oil)"),)

    def apply(self, spec, g):
        """Set the tension and compression stiffness to k_s [N/m]; the model is no longer rigid.

        Parameters
        ----------
        spec : KernelSpec
            The kernel specification being filled (changed in place).
        g : callable
            ``g(canonical_name) -> float``: the element's parameter values (SI).
        """
        spec.p[K.P_KT] = spec.p[K.P_KC] = g("k_s")
        spec.rigid = False


@register_element
class StiffnessAsymmetry(Element):
    r"""Asymmetric series stiffness: k_t for a stretched spring (F > 0), k_c for a compressed one."""

    name = "stiffness_asymmetry"
    role = "series"
    replaces = ("series_stiffness",)
    doc = "series stiffness differing in tension (k_t) and compression (k_c)"
    params = (
        Param("k_t", "N/m", 10e6, 1e4, 1e10, doc="series stiffness in tension"),
        Param("k_c", "N/m", 10e6, 1e4, 1e10, doc="series stiffness in compression"),
    )

    def apply(self, spec, g):
        """Set the tension stiffness k_t and the compression stiffness k_c [N/m]; the model is no
        longer rigid.

        Parameters
        ----------
        spec : KernelSpec
            The kernel specification being filled (changed in place).
        g : callable
            ``g(canonical_name) -> float``: the element's parameter values (SI).
        """
        spec.p[K.P_KT] = g("k_t")
        spec.p[K.P_KC] = g("k_c")
        spec.rigid = False


@register_element
class Backlash(Element):
    r"""Free play of half-width p in the joints: zero force while |x - x_d| <= p."""

    name = "backlash"
    role = "play"
    doc = "free play in the joints (zero-force plateau of half-width play)"
    params = (Param("play", "m", 0.2e-3, 0.0, 0.02, doc="half-width of the free play"),)

    def apply(self, spec, g):
        """Set the half-width of the free play [m] in the series path.

        Parameters
        ----------
        spec : KernelSpec
            The kernel specification being filled (changed in place).
        g : callable
            ``g(canonical_name) -> float``: the element's parameter values (SI).

        Raises
        ------
        ModelError
            If the model has no series stiffness (the play sits in the series path).
        """
        if spec.rigid:
            raise ModelError("backlash needs a series stiffness (it sits in the series path)")
        spec.p[K.P_PLAY] = g("play")


@register_element
class InternalMass(Element):
    r"""Concentrated mass between series spring and dashpot:
    :math:`m \ddot x_d = k_s (x - x_d) - f_d(\dot x_d)` (iFSD paper, seed 000)."""

    name = "internal_mass"
    role = "mass"
    doc = "internal (piston + oil column) mass between series spring and dashpot"
    params = (Param("m_int", "kg", 5.0, 0.0, 1e4, doc="internal moving mass"),)

    def apply(self, spec, g):
        """Set the internal mass m_int [kg] at the piston node (the kernel then integrates the 2-DOF
        model by the trapezoidal rule).

        Parameters
        ----------
        spec : KernelSpec
            The kernel specification being filled (changed in place).
        g : callable
            ``g(canonical_name) -> float``: the element's parameter values (SI).

        Raises
        ------
        ModelError
            If the model has no series stiffness.
        """
        if spec.rigid:
            raise ModelError("internal_mass needs a series stiffness to sit behind")
        spec.p[K.P_MASS] = g("m_int")


# ---------------------------------------------------------------------------------------------
# dashpot laws
# ---------------------------------------------------------------------------------------------
def _set_law(spec: KernelSpec, law_type: int, lp: np.ndarray, min_slope: float) -> None:
    if spec.law_type != -1:
        raise ModelError("a model has exactly one dashpot law")
    spec.law_type = law_type
    spec.law_params = np.ascontiguousarray(lp, dtype=float)
    spec.law_min_slope = float(min_slope)
    spec.p[K.P_LAW] = law_type


def pwl_table(v_points, f_points, slope_below, slope_above) -> np.ndarray:
    """Kernel layout of a piecewise-linear law."""
    v = np.asarray(v_points, dtype=float)
    f = np.asarray(f_points, dtype=float)
    if v.ndim != 1 or v.shape != f.shape or len(v) < 2:
        raise ModelError("a table law needs at least two (v, F) points")
    if np.any(np.diff(v) <= 0):
        raise ModelError("table law velocities must be strictly ascending")
    if np.any(np.diff(f) <= 0) or slope_below <= 0 or slope_above <= 0:
        raise ModelError("table law forces must be strictly increasing with velocity "
                         "(a dashpot dissipates)")
    return np.concatenate([[len(v)], v, f, [slope_below, slope_above], np.diff(f) / np.diff(v)])


_C = dict(min=1e1, max=1e8)


@register_element
class LinearLaw(Element):
    r"""Linear dashpot :math:`F = c\,v`."""

    name = "linear"
    role = "law"
    doc = "linear dashpot F = c v"
    params = (Param("c", "N s/m", 100e3, 1e1, 1e9, doc="damping coefficient"),)

    def apply(self, spec, g):
        """Set the law to the two-point table of F = c v (c [N s/m]), extrapolated with slope c.

        Raises
        ------
        ModelError
            If the model has a dashpot law already.

        Parameters
        ----------
        spec : KernelSpec
            The kernel specification being filled (changed in place).
        g : callable
            ``g(canonical_name) -> float``: the element's parameter values (SI).
        """
        c = g("c")
        _set_law(spec, K.LAW_PWL, pwl_table([-1.0, 1.0], [-c, c], c, c), c)


_BILINEAR = (
    Param("c1_rebound", "N s/m", 250e3, **_C, doc="rebound damping below the knee"),
    Param("v_knee_rebound", "m/s", 0.03, 1e-4, 2.0, doc="rebound blow-off (knee) velocity"),
    Param("c2_rebound", "N s/m", 20e3, **_C, doc="rebound damping above the knee"),
    Param("c1_compression", "N s/m", 250e3, **_C, doc="compression damping below the knee"),
    Param("v_knee_compression", "m/s", 0.03, 1e-4, 2.0,
          doc="compression blow-off (knee) velocity, as a positive number"),
    Param("c2_compression", "N s/m", 20e3, **_C, doc="compression damping above the knee"),
)


@register_element
class BilinearLaw(Element):
    r"""Asymmetric bilinear dashpot with blow-off (see :func:`dampfit.models.laws.bilinear`)."""

    name = "bilinear"
    role = "law"
    doc = "bilinear dashpot with blow-off knee, separate rebound/compression branches"
    params = _BILINEAR

    def apply(self, spec, g):
        """Set the law to the piecewise-linear table of the asymmetric bilinear dashpot: slopes c1 up
        to the knee velocities and c2 beyond them [N s/m], knees v_knee [m/s] per direction.

        Raises
        ------
        ModelError
            If the model has a dashpot law already.

        Parameters
        ----------
        spec : KernelSpec
            The kernel specification being filled (changed in place).
        g : callable
            ``g(canonical_name) -> float``: the element's parameter values (SI).
        """
        c1r, vkr, c2r = g("c1_rebound"), g("v_knee_rebound"), g("c2_rebound")
        c1c, vkc, c2c = g("c1_compression"), g("v_knee_compression"), g("c2_compression")
        lp = pwl_table([-vkc, 0.0, vkr], [-c1c * vkc, 0.0, c1r * vkr], c2c, c2r)
        _set_law(spec, K.LAW_PWL, lp, min(c1r, c2r, c1c, c2c))


@register_element
class SmoothBilinearLaw(Element):
    r"""Differentiable bilinear variant :math:`F = c_2 v + (c_1 - c_2) v_k \tanh(v/v_k)`."""

    name = "smooth_bilinear"
    role = "law"
    doc = "smooth (tanh-blended) bilinear dashpot, same parameters as bilinear"
    params = _BILINEAR

    def apply(self, spec, g):
        """Set the law to a fine table (TAB_POINTS geometric points a side) of the smooth bilinear law
        F = c2 v + (c1 - c2) v_k tanh(v / v_k) per direction.

        Raises
        ------
        ModelError
            If the model has a dashpot law already.

        Parameters
        ----------
        spec : KernelSpec
            The kernel specification being filled (changed in place).
        g : callable
            ``g(canonical_name) -> float``: the element's parameter values (SI).
        """
        c1r, vkr, c2r = g("c1_rebound"), g("v_knee_rebound"), g("c2_rebound")
        c1c, vkc, c2c = g("c1_compression"), g("v_knee_compression"), g("c2_compression")
        s = np.geomspace(1e-3, 2e3, TAB_POINTS)
        v = np.concatenate([-vkc * s[::-1], [0.0], vkr * s])
        f = laws.smooth_bilinear(v, c1r, vkr, c2r, c1c, vkc, c2c)
        _set_law(spec, K.LAW_SMOOTH, pwl_table(v, f, c2c, c2r), min(c1r, c2r, c1c, c2c))


# curved laws reach the kernel as fine tables: TAB_POINTS geometric points per side, which
# keeps the interpolation error below 1e-5 of the force (tested in tests/models/test_laws.py)
TAB_POINTS = 2000
# ... except the power law, whose table is spaced for that error from its exponent
# (power_law_points): every point costs the kernel an event where the velocity crosses it
TAB_TOL = 1e-5
POWER_MIN_POINTS = 16
POWER_MAX_POINTS = 8000


def power_law_points(n: float, v_lin: float = 1e-3, v_max: float = 20.0,
                     tol: float = TAB_TOL) -> int:
    r"""Geometric points from v_lin to v_max [m/s] that keep the chord of
    :math:`c\,v^n` within ``tol`` of the force.

    On :math:`[v, r v]` the chord's error is at most :math:`|f''|\,(r v - v)^2 / 8`, which
    relative to :math:`f(v)` is :math:`|n (n - 1)|\,(r - 1)^2 / 8` to leading order: the
    ratio :math:`r = 1 + \sqrt{8\,\mathrm{tol}'/|n(n-1)|}` with half the tolerance (the
    higher-order terms and the force at the interval's far end).  n = 0.4: 774 points, where
    2000 were used for every exponent (and too few for n = 3, 1.9e-5).

    Parameters
    ----------
    n : float
        The exponent [-].
    v_lin, v_max : float
        The table's first and last speed [m/s].
    tol : float
        Relative interpolation error allowed.

    Returns
    -------
    int
        Points, between POWER_MIN_POINTS and POWER_MAX_POINTS.
    """
    curv = abs(n * (n - 1.0))
    if curv < 1e-12:
        return POWER_MIN_POINTS
    step = math.sqrt(8.0 * 0.5 * tol / curv)
    pts = math.ceil(math.log(v_max / v_lin) / math.log1p(step)) + 1
    return int(min(max(pts, POWER_MIN_POINTS), POWER_MAX_POINTS))


@register_element
class PowerLaw(Element):
    r"""Power-law dashpot :math:`F = \mathrm{sign}(v)\,c\,|v|^n` (linear below 1 mm/s)."""

    name = "power_law"
    role = "law"
    doc = "power-law dashpot F = sign(v) c |v|^n per direction"
    params = (
        Param("c_rebound", "N (s/m)^n", 40e3, 1.0, 1e9, doc="rebound coefficient"),
        Param("n_rebound", "-", 0.5, 0.05, 3.0, doc="rebound exponent"),
        Param("c_compression", "N (s/m)^n", 40e3, 1.0, 1e9, doc="compression coefficient"),
        Param("n_compression", "-", 0.5, 0.05, 3.0, doc="compression exponent"),
    )
    v_lin = 1e-3

    def apply(self, spec, g):
        """Set the law to a fine table (geometric points a side, 1 mm/s to 20 m/s, as many as
        :func:`power_law_points` asks for the exponent) of F = sign(v) c |v|^n per direction,
        linear below 1 mm/s; c in N (s/m)^n.

        Raises
        ------
        ModelError
            If the model has a dashpot law already.

        Parameters
        ----------
        spec : KernelSpec
            The kernel specification being filled (changed in place).
        g : callable
            ``g(canonical_name) -> float``: the element's parameter values (SI).
        """
        cr, nr, cc, nc = g("c_rebound"), g("n_rebound"), g("c_compression"), g("n_compression")
        sr = np.geomspace(self.v_lin, 20.0, power_law_points(nr, self.v_lin))
        sc = np.geomspace(self.v_lin, 20.0, power_law_points(nc, self.v_lin))
        v = np.concatenate([-sc[::-1], [0.0], sr])
        f = laws.power_law(v, cr, nr, cc, nc, self.v_lin)
        lo = cc * nc * 20.0 ** (nc - 1.0)
        hi = cr * nr * 20.0 ** (nr - 1.0)
        slopes = (np.diff(f) / np.diff(v))[np.abs(v[1:]) <= 1.0]  # the range a damper sees
        _set_law(spec, K.LAW_POWER, pwl_table(v, f, lo, hi), float(slopes.min()))


class TableLaw(Element):
    r"""Piecewise-linear dashpot through a measured F–v characteristic, scaled by ``table_scale``.
    Built in code or from a card: ``TableLaw(v_points, f_points)``."""

    name = "table"
    role = "law"
    doc = "piecewise-linear dashpot through a measured F-v table"
    params = (Param("table_scale", "-", 1.0, 0.01, 100.0, doc="factor on the table forces"),)

    def __init__(self, v_points=None, f_points=None, names=None, **defaults):
        super().__init__(names, **defaults)
        if v_points is None or f_points is None:
            raise ModelError("the table law needs a measured characteristic: "
                             "TableLaw(v_points [m/s], f_points [N])")
        self.v_points = np.asarray(v_points, dtype=float)
        self.f_points = np.asarray(f_points, dtype=float)
        pwl_table(self.v_points, self.f_points, 1.0, 1.0)  # validate now
        self._s_lo = (self.f_points[1] - self.f_points[0]) / (self.v_points[1] - self.v_points[0])
        self._s_hi = (self.f_points[-1] - self.f_points[-2]) / (self.v_points[-1] - self.v_points[-2])

    def apply(self, spec, g):
        """Set the law to the measured table with its forces scaled by ``table_scale`` [-],
        extrapolated with the end slopes.

        Raises
        ------
        ModelError
            If the model has a dashpot law already.

        Parameters
        ----------
        spec : KernelSpec
            The kernel specification being filled (changed in place).
        g : callable
            ``g(canonical_name) -> float``: the element's parameter values (SI).
        """
        s = g("table_scale")
        lp = pwl_table(self.v_points, s * self.f_points, s * self._s_lo, s * self._s_hi)
        slopes = s * np.diff(self.f_points) / np.diff(self.v_points)
        _set_law(spec, K.LAW_PWL, lp, float(slopes.min()))


_ELEMENTS[TableLaw.name] = TableLaw


# ---------------------------------------------------------------------------------------------
# parallel elements at the piston node
# ---------------------------------------------------------------------------------------------
@register_element
class Friction(Element):
    r"""Dry (seal) friction :math:`F = f_c\,g(v/v_\epsilon)`, g the piecewise-linear algebraic
    sigmoid of :func:`dampfit.models.laws.coulomb_friction` (u / sqrt(1 + u^2) within 0.1 % of f_c),
    v_eps = 1 mm/s: +f_c in rebound, -f_c in compression, the loop work of a sine of amplitude
    A is 4 A f_c per cycle."""

    name = "friction"
    role = "parallel"
    doc = "dry (seal) friction f_c g(v / 1 mm/s), the same level in both directions"
    params = (Param("f_c", "N", 100.0, 0.0, 1e6, doc="dry friction force"),)

    def apply(self, spec, g):
        """Add the dry friction level f_c [N] to both directions (rebound and compression slots).

        Parameters
        ----------
        spec : KernelSpec
            The kernel specification being filled (changed in place).
        g : callable
            ``g(canonical_name) -> float``: the element's parameter values (SI).
        """
        spec.p[K.P_FC] += g("f_c")
        spec.p[K.P_FCC] += g("f_c")


@register_element
class FrictionAsymmetry(Element):
    r"""Dry friction of a different level in the two directions: :math:`F = f_r\,g(v/v_\epsilon)`
    for v > 0 and :math:`F = f_c\,g(v/v_\epsilon)` (negative) for v < 0, g as in
    :class:`Friction`.  The loop work of a sine of amplitude A is 2 A (f_r + f_c) per cycle.
    A band brake or a seal pack pressed harder one way.  Note that with a per-test load-cell
    offset only the free play (or a test at rest) can tell the difference f_r - f_c from the
    offset: without one they trade against each other."""

    name = "friction_asymmetry"
    role = "parallel"
    replaces = ("friction",)
    doc = "dry friction of level f_c_rebound (v > 0) and f_c_compression (v < 0)"
    params = (
        Param("f_c_rebound", "N", 100.0, 0.0, 1e6, doc="dry friction force in rebound"),
        Param("f_c_compression", "N", 100.0, 0.0, 1e6, doc="dry friction force in compression"),
    )

    def apply(self, spec, g):
        """Add the dry friction levels f_c_rebound and f_c_compression [N] to their direction's slot.

        Parameters
        ----------
        spec : KernelSpec
            The kernel specification being filled (changed in place).
        g : callable
            ``g(canonical_name) -> float``: the element's parameter values (SI).
        """
        spec.p[K.P_FC] += g("f_c_rebound")
        spec.p[K.P_FCC] += g("f_c_compression")


@register_element
class FrictionTransition(Element):
    r"""Regularised dry friction with a transition velocity: the friction rises linearly up to
    v_eps and stays at its level beyond, :math:`F = f_c\,\mathrm{sat}(v/v_\epsilon)` (per
    direction with ``friction_asymmetry``) - what simulators call the friction transition
    velocity (Adams).  Without this element the friction is the sigmoid of :class:`Friction`
    with v_eps = 1 mm/s.  A band or a seal whose friction builds up over a speed range; it goes
    with ``friction`` or ``friction_asymmetry``."""

    name = "friction_transition"
    role = "parallel"
    doc = "friction rising linearly up to the transition velocity v_eps, then its level"
    params = (Param("v_eps", "m/s", 1e-3, 1e-5, 0.2, doc="friction transition velocity"),)

    def apply(self, spec, g):
        """Set the transition velocity v_eps [m/s] and switch the friction to the linear ramp
        f_c sat(v / v_eps).

        Parameters
        ----------
        spec : KernelSpec
            The kernel specification being filled (changed in place).
        g : callable
            ``g(canonical_name) -> float``: the element's parameter values (SI).
        """
        spec.p[K.P_VEPS] = g("v_eps")
        spec.p[K.P_FRAMP] = 1.0


def _one_hysteretic(spec: KernelSpec, name: str) -> None:
    """Refuse a second element with a hysteretic variable (bouc_wen, spencer and lugre share
    the kernel's state S_Z: a model has one of them at most)."""
    have = [n for n, slot in (("bouc_wen", K.P_BW), ("spencer", K.P_SP), ("lugre", K.P_LG))
            if spec.p[slot] > 0]
    if have:
        raise ModelError(f"{name} and {have[0]} each carry their own hysteretic variable: a "
                         "model takes one of them")


@register_element
class BoucWen(Element):
    r"""Bouc-Wen hysteresis, the pre-yield branch of MR and friction devices (standard form):

    .. math:: F_h = \alpha k x + (1 - \alpha) k z, \qquad
              \dot z = A \dot x - \beta |\dot x| |z|^{n-1} z - \gamma \dot x |z|^n

    x [m] the rod displacement, z [m] the hysteretic displacement, k [N/m] the pre-yield
    stiffness, alpha [-] its elastic share, A [-], beta and gamma [1/m^n], n [-].  With the
    dashpot law (``linear``: c x') it is the model F = alpha k x + (1 - alpha) k z + c x'.
    z is a function of the path of x (rate-independent): under a monotone stroke it tends to
    z_y = (A / (beta + gamma))^(1/n) (the yield displacement), so the hysteretic force saturates
    at (1 - alpha) k z_y, the yield force a Bingham model calls its dry friction.  The loop is
    dissipative and z bounded for beta >= |gamma| and beta + gamma > 0: gamma is therefore
    given as the ratio ``gamma_ratio_bw`` = gamma / beta in [-0.99, 1], a box a fitter can
    search without meeting the edge of the valid set.  A and k trade against each other
    through the scaling of z, so A is fixed at 1 by default.  Rigid models only (no series
    stiffness): z is driven by the rod's travel, which a series spring would share."""

    name = "bouc_wen"
    role = "parallel"
    doc = "Bouc-Wen hysteresis alpha k x + (1 - alpha) k z (pre-yield branch of MR dampers)"
    params = (
        Param("k_bw", "N/m", 1e5, 0.0, 1e10, doc="pre-yield stiffness of the hysteretic element"),
        Param("alpha_bw", "-", 0.05, 0.0, 1.0, doc="share of k acting as a plain spring (post-yield "
              "stiffness / k)"),
        Param("a_bw", "-", 1.0, 1e-3, 1e3, vary=False, doc="Bouc-Wen A (scales z; fixed at 1)"),
        Param("beta_bw", "1/m^n", 1e3, 1.0, 1e12, doc="Bouc-Wen beta (loop shape, with gamma)"),
        Param("gamma_ratio_bw", "-", 0.5, -0.99, 1.0,
              doc="Bouc-Wen gamma / beta (gamma = gamma_ratio_bw beta, |gamma| <= beta)"),
        Param("n_bw", "-", 1.0, 1.0, 4.0, vary=False, doc="Bouc-Wen exponent (sharpness of yield)"),
    )

    def apply(self, spec, g):
        """Switch the Bouc-Wen element on and set k_bw [N/m], alpha_bw, a_bw [-], beta_bw [1/m^n],
        gamma_ratio_bw (the kernel takes gamma = gamma_ratio_bw beta) and n_bw [-].

        Raises
        ------
        ModelError
            If the model has a series stiffness (z is driven by the rod's travel).

        Parameters
        ----------
        spec : KernelSpec
            The kernel specification being filled (changed in place).
        g : callable
            ``g(canonical_name) -> float``: the element's parameter values (SI).
        """
        if not spec.rigid:
            raise ModelError("bouc_wen needs a rigid model (no series stiffness): its z is "
                             "driven by the rod's travel; use bingham or dashpot-type models")
        _one_hysteretic(spec, "bouc_wen")
        spec.p[K.P_BW] = 1.0
        spec.p[K.P_BWK] = g("k_bw")
        spec.p[K.P_BWAL] = g("alpha_bw")
        spec.p[K.P_BWA] = g("a_bw")
        spec.p[K.P_BWB] = g("beta_bw")
        spec.p[K.P_BWG] = g("gamma_ratio_bw")  # the kernel takes gamma = ratio * beta
        spec.p[K.P_BWN] = g("n_bw")


@register_element
class Spencer(Element):
    r"""Spencer's modified Bouc-Wen model of an MR damper (Spencer, Dyke, Sain and Carlson,
    J. Eng. Mech. 123(3), 1997): a Bouc-Wen element, a dashpot c0 and a spring k0 in parallel
    between the rod x and an internal point y, a dashpot c1 from y to ground:

    .. math:: F = c_1 \dot y \; (+ k_1 x), \qquad
              \dot y = \frac{\alpha z + c_0 \dot x + k_0 (x - y)}{c_0 + c_1}, \qquad
              \dot z = -\gamma |\dot w| z |z|^{n-1} - \beta \dot w |z|^n + A \dot w,
              \quad w = x - y

    x [m] the rod, y [m] the internal displacement, z [m] the hysteretic variable, alpha [N/m],
    c0 [N s/m] (the damping at large velocities), k0 [N/m] (the stiffness at large
    velocities), c1 [N s/m] (the dashpot that rolls the force off at low velocities after a
    reversal), A [-], gamma and beta [1/m^n], n [-]; the accumulator stiffness k1 [N/m] is the
    model's parallel stiffness (its preload k1 x0 the load-cell offset).  Equivalently
    F = alpha z + c0 w' + k0 w with w' = (c1 x' - alpha z - k0 w) / (c0 + c1).  z is a function
    of the path of w (rate-independent, as in :class:`BoucWen`): bounded and the loop
    dissipative for gamma >= |beta|, so beta is given as the ratio ``beta_ratio_sp`` =
    beta / gamma in [-0.99, 1].  Yield force about alpha z_y with z_y = (A / (gamma +
    beta))^(1/n); post-yield damping about c0 (c1 >> c0 and k0 small over a cycle).  A and
    alpha trade through the scaling of z, so A is fixed by default.

    **The control input**, as in the paper: alpha, c0 and c1 are affine in a filtered input u,

    .. math:: \alpha = \alpha_a + \alpha_b u, \quad c_0 = c_{0a} + c_{0b} u, \quad
              c_1 = c_{1a} + c_{1b} u, \qquad \dot u = -\eta (u - v)

    with v the commanded input (a coil current [A] or a voltage [V], linear between samples;
    ``simulate(..., control=v)``), ``alpha_sp``, ``c0_sp``, ``c1_sp`` the values at u = 0,
    ``alpha_b_sp`` [N/m per A or V], ``c0_b_sp`` and ``c1_b_sp`` [N s/m per A or V] the slopes
    (0 by default: one operating point) and ``eta_sp`` [1/s] the filter (the MR fluid's and
    the coil's first-order lag; 0 by default: no filter, u = v).  The filter is solved exactly
    over each interval (stable for any eta); a coefficient the affine law would take below 0
    (c1 below 1 N s/m) is held there.  A test at a constant input does not show eta (u = v
    throughout): it needs a step of the input, so it is a stated value, not a fitted one,
    unless a test has such a step.  At one operating point the laws against the input can also
    be those of :mod:`dampfit.models.control` (``dampfit fit --by-control --order 1``).

    Integrated in w by TR-BDF2 over sub-steps of at most ``kernel.SP_H`` (each stage a
    safeguarded Newton on one bounded monotone equation, its coefficients at the filtered
    input of the stage's time: stable however stiff the pre-yield branch, (alpha A + k0) /
    (c0 + c1)).  It is the model's dashpot law (no other law beside it); rigid models only."""

    name = "spencer"
    role = "law"
    doc = ("Spencer's modified Bouc-Wen MR damper: F = c1 y', (c0 + c1) y' = alpha z + c0 x' "
           "+ k0 (x - y), z' Bouc-Wen in x - y")
    params = (
        Param("alpha_sp", "N/m", 5e4, 0.0, 1e10, doc="Bouc-Wen stiffness on z (yield force "
              "~ alpha z_y)"),
        Param("c0_sp", "N s/m", 2e3, 1.0, 1e8, doc="viscous damping at large velocities"),
        Param("k0_sp", "N/m", 5e3, 0.0, 1e9, doc="stiffness at large velocities"),
        Param("c1_sp", "N s/m", 3e4, 1.0, 1e9, doc="dashpot of the roll-off at low velocities"),
        Param("a_sp", "-", 300.0, 1e-3, 1e5, vary=False, doc="Bouc-Wen A (scales z; fixed)"),
        Param("gamma_sp", "1/m^n", 3.6e6, 1.0, 1e14, doc="Bouc-Wen gamma, the |w'| term"),
        Param("beta_ratio_sp", "-", 1.0, -0.99, 1.0,
              doc="Bouc-Wen beta / gamma (beta = beta_ratio_sp gamma, |beta| <= gamma)"),
        Param("n_sp", "-", 2.0, 1.0, 4.0, vary=False, doc="Bouc-Wen exponent"),
        Param("alpha_b_sp", "N/m/u", 0.0, -1e10, 1e10, vary=False,
              doc="slope of alpha against the control input u (per A or V)"),
        Param("c0_b_sp", "N s/m/u", 0.0, -1e8, 1e8, vary=False,
              doc="slope of c0 against the control input u (per A or V)"),
        Param("c1_b_sp", "N s/m/u", 0.0, -1e9, 1e9, vary=False,
              doc="slope of c1 against the control input u (per A or V)"),
        Param("eta_sp", "1/s", 0.0, 0.0, 1e6, vary=False,
              doc="the input filter u' = -eta (u - v) (0: none, u = v)"),
    )

    def apply(self, spec, g):
        """Switch Spencer's model on: alpha_sp [N/m], c0_sp, c1_sp [N s/m], k0_sp [N/m], a_sp,
        gamma_sp [1/m^n], beta_ratio_sp and n_sp [-], the input's slopes alpha_b_sp, c0_b_sp,
        c1_b_sp and its filter eta_sp [1/s]; the model's law is this element (the
        kernel's law table a zero force: the force is c1 y').

        Raises
        ------
        ModelError
            If the model has a series stiffness, another law or a Bouc-Wen element.

        Parameters
        ----------
        spec : KernelSpec
            The kernel specification being filled (changed in place).
        g : callable
            ``g(canonical_name) -> float``: the element's parameter values (SI).
        """
        if not spec.rigid:
            raise ModelError("spencer needs a rigid model (no series stiffness): its internal "
                             "displacement is driven by the rod")
        _one_hysteretic(spec, "spencer")
        # the law table: a zero force (the dashpots are the element's own)
        zero = np.array([2.0, -1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0])
        _set_law(spec, K.LAW_PWL, zero, g("c0_sp"))
        spec.p[K.P_SP] = 1.0
        spec.p[K.P_SPAL] = g("alpha_sp")
        spec.p[K.P_SPC0] = g("c0_sp")
        spec.p[K.P_SPK0] = g("k0_sp")
        spec.p[K.P_SPC1] = g("c1_sp")
        spec.p[K.P_SPA] = g("a_sp")
        spec.p[K.P_SPG] = g("gamma_sp")
        spec.p[K.P_SPBR] = g("beta_ratio_sp")
        spec.p[K.P_SPN] = g("n_sp")
        spec.p[K.P_SPALB] = g("alpha_b_sp")
        spec.p[K.P_SPC0B] = g("c0_b_sp")
        spec.p[K.P_SPC1B] = g("c1_b_sp")
        spec.p[K.P_SPETA] = g("eta_sp")


@register_element
class LuGre(Element):
    r"""LuGre dry friction (Canudas de Wit, Olsson, Astrom and Lischinsky, IEEE Trans. Autom.
    Control 40(3), 1995) on a slider that the rod drives through a free play: the friction
    device's pre-sliding, its breakaway and its play in one element.

    .. math:: F = \sigma_0 z, \qquad
              \frac{dz}{dt} = \dot s - \sigma_0 \frac{|\dot s|}{g(\dot s)} z, \qquad
              g(v) = F_c + (F_s - F_c)\, e^{-(v / v_s)^2}

    s [m] the slider, z [m] the bristles' mean deflection, sigma0 [N/m] their stiffness (the
    pre-sliding stiffness: the slope of the loop just after a reversal), F_c [N] the Coulomb
    level, F_s [N] the breakaway (static) level reached at low speed, v_s [m/s] the Stribeck
    velocity over which the level falls from F_s to F_c.  With F_s = F_c it is Dahl's model
    (exponent 1).  The viscous friction sigma2 s' is the model's dashpot law beside it
    (``lugre``: the linear law, ``sigma2``).  The bristle damping sigma1 of the paper is left
    out: with a play the bristles' force must vanish where the rod leaves the slider, and a
    massless slider with sigma1 would carry a force in the gap.

    **The free play** of half-width p [m] (``play_lg``; 0 by default, free in ``lugre_play``):
    the rod x meets the slider at x - s = +-p.  In contact the slider moves with the rod
    (s' = x'); pushed back, the bristles unload, and where their force reaches zero the rod
    leaves the slider, which rests (s' = 0, F = 0), until the rod has crossed the gap 2p and
    meets the slider's other side.  The whole of it is a map of the rod's travel, exact in
    closed form for a Stribeck level held over a sample (g at the sample's mean speed): the
    cost does not depend on sigma0.  Rigid models only (no series stiffness: sigma0 is the
    device's compliance)."""

    name = "lugre"
    role = "parallel"
    doc = "LuGre friction sigma0 z through a free play (breakaway F_s, Coulomb F_c, Stribeck v_s)"
    params = (
        Param("sigma0_lg", "N/m", 1e7, 1e2, 1e13, doc="bristle (pre-sliding) stiffness"),
        Param("fc_lg", "N", 1e3, 1e-3, 1e7, doc="Coulomb friction level"),
        Param("fs_lg", "N", 1.2e3, 1e-3, 1e7, doc="breakaway (static) friction level"),
        Param("vs_lg", "m/s", 5e-3, 1e-5, 1.0, doc="Stribeck velocity"),
        Param("play_lg", "m", 0.0, 0.0, 0.02, vary=False,
              doc="half-width of the free play between the rod and the slider"),
    )

    def apply(self, spec, g):
        """Switch the LuGre element on: sigma0_lg [N/m], fc_lg and fs_lg [N], vs_lg [m/s] and
        play_lg [m].

        Raises
        ------
        ModelError
            If the model has a series stiffness, a Bouc-Wen element or Spencer's model (each
            carries its own hysteretic variable).

        Parameters
        ----------
        spec : KernelSpec
            The kernel specification being filled (changed in place).
        g : callable
            ``g(canonical_name) -> float``: the element's parameter values (SI).
        """
        if not spec.rigid:
            raise ModelError("lugre needs a rigid model (no series stiffness): its bristle "
                             "stiffness sigma0 is the device's compliance")
        _one_hysteretic(spec, "lugre")
        spec.p[K.P_LG] = 1.0
        spec.p[K.P_LGS0] = g("sigma0_lg")
        spec.p[K.P_LGFC] = g("fc_lg")
        spec.p[K.P_LGFS] = g("fs_lg")
        spec.p[K.P_LGVS] = g("vs_lg")
        spec.p[K.P_LGB] = g("play_lg")


@register_element
class LuGreAsymmetry(Element):
    r"""The LuGre device's levels per direction: :math:`g(v)` of :class:`LuGre` with
    ``fc_lg``, ``fs_lg`` when the slider moves forwards (rebound, extension) and
    ``fc_lg_compression``, ``fs_lg_compression`` backwards (a band or a shoe that grips
    harder one way).  Goes with ``lugre``."""

    name = "lugre_asymmetry"
    role = "parallel"
    doc = "LuGre friction levels per direction (compression levels of their own)"
    params = (
        Param("fc_lg_compression", "N", 1e3, 1e-3, 1e7,
              doc="Coulomb friction level in compression"),
        Param("fs_lg_compression", "N", 1.2e3, 1e-3, 1e7,
              doc="breakaway (static) friction level in compression"),
    )

    def apply(self, spec, g):
        """Set the compression levels fc_lg_compression, fs_lg_compression [N].

        Raises
        ------
        ModelError
            If the model has no ``lugre`` element before it.

        Parameters
        ----------
        spec : KernelSpec
            The kernel specification being filled (changed in place).
        g : callable
            ``g(canonical_name) -> float``: the element's parameter values (SI).
        """
        if not spec.p[K.P_LG] > 0:
            raise ModelError("lugre_asymmetry goes with lugre (after it)")
        spec.p[K.P_LGAS] = 1.0
        spec.p[K.P_LGFCC] = g("fc_lg_compression")
        spec.p[K.P_LGFSC] = g("fs_lg_compression")


@register_element
class GasSpring(Element):
    r"""Gas spring :math:`F = f_{gas} + k_{gas} x_d` (preload at mid position + stiffness)."""

    name = "gas_spring"
    role = "parallel"
    doc = "gas preload f_gas (at mid position) and gas stiffness k_gas"
    params = (
        Param("f_gas", "N", 0.0, -1e6, 1e6, doc="gas force at mid position (tension positive)"),
        Param("k_gas", "N/m", 0.0, -1e7, 1e7, doc="gas spring stiffness"),
    )

    def apply(self, spec, g):
        """Add the gas preload f_gas [N] and the gas stiffness k_gas [N/m] to the parallel force
        k_par x_d + f_par at the piston node.

        Parameters
        ----------
        spec : KernelSpec
            The kernel specification being filled (changed in place).
        g : callable
            ``g(canonical_name) -> float``: the element's parameter values (SI).
        """
        spec.p[K.P_FPAR] += g("f_gas")
        spec.p[K.P_KPAR] += g("k_gas")


@register_element
class ParallelStiffness(Element):
    r"""Oil ("additional") stiffness k_c in parallel with the dashpot (equivalent-parameter model)."""

    name = "parallel_stiffness"
    role = "parallel"
    doc = "stiffness k_c in parallel with the dashpot (oil stiffness)"
    params = (Param("k_c", "N/m", 4e6, 0.0, 1e10, doc="stiffness parallel to the dashpot"),)

    def apply(self, spec, g):
        """Add the oil stiffness k_c [N/m] to the parallel stiffness k_par at the piston node.

        Parameters
        ----------
        spec : KernelSpec
            The kernel specification being filled (changed in place).
        g : callable
            ``g(canonical_name) -> float``: the element's parameter values (SI).
        """
        spec.p[K.P_KPAR] += g("k_c")


# ---------------------------------------------------------------------------------------------
# valves
# ---------------------------------------------------------------------------------------------
@register_element
class FsdBypass(Element):
    r"""Frequency-selective (FSD) by-pass (iFSD paper, seed 000).

    A reservoir chamber empties while the piston keeps one direction and refills at once when
    it reverses: q' = 1/t_open while sign(v_d) is unchanged, q = 0 at a reversal.  When empty
    (q >= 1) the by-pass opens with time constant tau_valve and the dashpot law is scaled to
    ``force_ratio`` of its closed-valve value.  Opening is governed by time, as observed: the
    same 5 mm travel opens at 10 mm/s (0.79 s per half cycle) but not at 30 mm/s (0.26 s).
    """

    name = "fsd_bypass"
    role = "valve"
    doc = "frequency-selective by-pass opening t_open after a reversal in monotonic strokes"
    params = (
        Param("t_open", "s", 0.4, 0.01, 100.0, doc="monotonic-stroke time that empties the reservoir"),
        Param("force_ratio", "-", 0.35, 0.01, 1.0, doc="open-valve force / closed-valve force"),
        Param("tau_valve", "s", 0.03, 1e-3, 5.0, vary=False, doc="valve opening time constant"),
    )

    def apply(self, spec, g):
        """Switch the FSD by-pass on and set t_open [s], force_ratio [-] and tau_valve [s]; the
        smallest scaling of the law becomes force_ratio times the previous one.

        Parameters
        ----------
        spec : KernelSpec
            The kernel specification being filled (changed in place).
        g : callable
            ``g(canonical_name) -> float``: the element's parameter values (SI).
        """
        spec.p[K.P_FSD] = 1.0
        spec.p[K.P_TOPEN] = g("t_open")
        spec.p[K.P_FSDR] = g("force_ratio")
        spec.p[K.P_TAUV] = g("tau_valve")
        spec.min_scale *= g("force_ratio")


@register_element
class PositionBypass(Element):
    r"""Position-dependent by-pass (PDYD, seed 001): beyond |x_d| > x_h the by-pass opens (over a
    port width x_width, smoothstep) and the dashpot law falls to ``force_ratio`` of its value."""

    name = "position_bypass"
    role = "valve"
    doc = "position-dependent by-pass cutting the force beyond |x| > x_h"
    params = (
        Param("x_h", "m", 0.04, 0.0, 1.0, doc="cutting position (mid-stroke = 0)"),
        Param("force_ratio", "-", 0.4, 0.01, 1.0, doc="open-valve force / closed-valve force"),
        Param("x_width", "m", 2e-3, 1e-5, 0.1, vary=False, doc="by-pass port width"),
    )

    def apply(self, spec, g):
        """Switch the position by-pass on and set x_h [m], force_ratio [-] and x_width [m]; the
        smallest scaling of the law becomes force_ratio times the previous one.

        Parameters
        ----------
        spec : KernelSpec
            The kernel specification being filled (changed in place).
        g : callable
            ``g(canonical_name) -> float``: the element's parameter values (SI).
        """
        spec.p[K.P_POS] = 1.0
        spec.p[K.P_XH] = g("x_h")
        spec.p[K.P_POSR] = g("force_ratio")
        spec.p[K.P_XW] = g("x_width")
        spec.min_scale *= g("force_ratio")


# ---------------------------------------------------------------------------------------------
# thermal
# ---------------------------------------------------------------------------------------------
@register_element
class ValveLag(Element):
    r"""Lag of the main valve: the valve reaches the opening the law asks for with a time
    constant :math:`\tau_{lag}` [s] (spring-loaded shims and the oil volume behind them).

    The valve answers the pressure: with :math:`c_F(F) = F / F_{law}^{-1}(F)` the law's secant
    coefficient [N s/m] at the force F (its slope at v = 0 for F = 0), the damping coefficient
    c of the valve follows

    .. math:: \tau_{lag} \dot c = c_F(c\, v_d) - c, \qquad F_{dashpot} = \sigma\, c\, v_d

    (sigma the valve and temperature scaling); settled, :math:`c v_d = F_{law}(v_d)`.  While
    the speed rises past the knee the valve is still too closed (force above the law), while it
    falls still too open (force below): the two branches of the F-v loop part above the knee,
    and only there; a linear law has a constant secant and shows no lag.  Under a constant
    force F the coefficient relaxes as
    :math:`c(t) = c_F(F) + (c_0 - c_F(F)) e^{-t/\tau_{lag}}` (the piston speed F / c(t)).
    It needs a series stiffness: the pressure lives in the compressible oil.
    """

    name = "valve_lag"
    role = "valve"
    doc = "lag of the main valve: the law's coefficient reached with time constant tau_lag"
    params = (Param("tau_lag", "s", 0.01, 1e-4, 1.0, doc="main-valve time constant"),)

    def apply(self, spec, g):
        """Set the main valve's time constant tau_lag [s].

        Parameters
        ----------
        spec : KernelSpec
            The kernel specification being filled (changed in place).
        g : callable
            ``g(canonical_name) -> float``: the element's parameter values (SI).

        Raises
        ------
        ModelError
            If the model has no series stiffness (the valve answers the pressure, which the
            compressible oil carries).
        """
        if spec.rigid:
            raise ModelError("valve_lag needs a series stiffness (the valve answers the "
                             "pressure, which the compressible oil carries)")
        spec.p[K.P_TAUL] = g("tau_lag")


@register_element
class ThermalFade(Element):
    r"""Damping falls with oil temperature: law scaled by max(1 - kappa (T - t_ref), 0.05).
    T comes from a temperature channel or from the ``thermal_mass`` element."""

    name = "thermal_fade"
    role = "thermal"
    doc = "damping falls by kappa per kelvin of oil temperature above t_ref"
    params = (
        Param("kappa", "1/K", 0.005, 0.0, 0.1, doc="relative loss of damping per kelvin"),
        Param("t_ref", "K", 293.15, 150.0, 500.0, vary=False, doc="reference temperature"),
    )

    def apply(self, spec, g):
        """Set kappa [1/K] and t_ref [K]; the smallest scaling of the law assumes up to 60 K of heating,
        max(1 - 60 kappa, 0.05).

        Parameters
        ----------
        spec : KernelSpec
            The kernel specification being filled (changed in place).
        g : callable
            ``g(canonical_name) -> float``: the element's parameter values (SI).
        """
        spec.p[K.P_KAPPA] = g("kappa")
        spec.p[K.P_TREF] = g("t_ref")
        spec.min_scale *= max(1.0 - g("kappa") * 60.0, 0.05)  # up to 60 K of heating


@register_element
class ThermalMass(Element):
    r"""Lumped thermal model of the damper: C dT/dt = P - G_th (T - T_amb), P = f_v v_d."""

    name = "thermal_mass"
    role = "thermal"
    doc = "lumped heat capacity heated by the dissipated power, cooled to ambient"
    params = (
        Param("heat_capacity", "J/K", 5000.0, 1.0, 1e8, vary=False, doc="heat capacity"),
        Param("heat_transfer", "W/K", 5.0, 0.0, 1e6, vary=False, doc="conductance to ambient"),
        Param("t_ambient", "K", 293.15, 150.0, 500.0, vary=False, doc="ambient temperature"),
    )

    def apply(self, spec, g):
        """Switch the lumped thermal mass on and set heat_capacity [J/K], heat_transfer [W/K] and
        t_ambient [K].

        Parameters
        ----------
        spec : KernelSpec
            The kernel specification being filled (changed in place).
        g : callable
            ``g(canonical_name) -> float``: the element's parameter values (SI).
        """
        spec.p[K.P_THM] = 1.0
        spec.p[K.P_CTH] = g("heat_capacity")
        spec.p[K.P_GTH] = g("heat_transfer")
        spec.p[K.P_TAMB] = g("t_ambient")


# ---------------------------------------------------------------------------------------------
# actuator (an active yaw damper: models.actuator)
# ---------------------------------------------------------------------------------------------
@register_element
class Actuator(Element):
    r"""Force actuator in parallel at the damper's ends (seed 004's ADD, models.actuator):
    F = F_passive + F_a, tau F_a' = sigma(x) clip(F_cmd, -F_max, F_max) - F_a, sigma = 1 for
    |x| <= x_lim, 0 beyond (its end stops)."""

    name = "actuator"
    role = "actuator"
    doc = "commanded force F_a (first-order lag tau, +-F_max, none beyond the stroke limit)"
    params = (Param("f_max", "N", 10e3, 0.0, 1e6, vary=False,
                    doc="largest actuator force (saturation of the command)"),
              Param("tau_act", "s", 0.05, 1e-4, 10.0, vary=False,
                    doc="actuator time constant (force bandwidth 1/(2 pi tau_act))"),
              Param("stroke_limit", "m", 0.05, 1e-4, 1.0, vary=False,
                    doc="stroke from mid-position beyond which the actuator does not push"))

    def apply(self, spec, g):
        """Set the actuator's F_max [N], time constant [s] and stroke limit [m].

        Parameters
        ----------
        spec : KernelSpec
            The kernel specification being filled (changed in place).
        g : callable
            ``g(canonical_name) -> float``: the element's parameter values (SI).
        """
        spec.has_actuator = True
        spec.act_f_max = g("f_max")
        spec.act_tau = g("tau_act")
        spec.act_stroke = g("stroke_limit")


# ---------------------------------------------------------------------------------------------
# measurement chain (bench-level, not part of the damper)
# ---------------------------------------------------------------------------------------------
@register_element
class Inertia(Element):
    r"""Moving mass between actuator and load cell: F_meas = F + mass * d2x/dt2."""

    name = "inertia"
    role = "measurement"
    doc = "moving mass seen by the load cell (fixture, rod eye)"
    params = (Param("mass", "kg", 0.0, -1e3, 1e4, doc="moving mass seen by the load cell"),)

    def apply(self, spec, g):
        """Set the moving mass [kg] of the measurement chain (applied after the damper).

        Parameters
        ----------
        spec : KernelSpec
            The kernel specification being filled (changed in place).
        g : callable
            ``g(canonical_name) -> float``: the element's parameter values (SI).
        """
        spec.moving_mass = g("mass")


@register_element
class Offset(Element):
    r"""Load-cell zero error: F_meas = F + offset."""

    name = "offset"
    role = "measurement"
    doc = "load-cell offset"
    params = (Param("offset", "N", 0.0, -1e6, 1e6, doc="load-cell zero offset"),)

    def apply(self, spec, g):
        """Set the load-cell offset [N] of the measurement chain (applied after the damper).

        Parameters
        ----------
        spec : KernelSpec
            The kernel specification being filled (changed in place).
        g : callable
            ``g(canonical_name) -> float``: the element's parameter values (SI).
        """
        spec.offset = g("offset")


@register_element
class ChannelDelay(Element):
    r"""Force channel lags displacement: F_meas(t) = F(t - delay) (DAQ filters, CAN latency)."""

    name = "channel_delay"
    role = "measurement"
    doc = "delay of the force channel against the displacement channel"
    params = (Param("delay", "s", 0.0, 0.0, 0.5, doc="force channel delay"),)

    def apply(self, spec, g):
        """Set the force channel's delay [s] of the measurement chain (applied after the damper).

        Parameters
        ----------
        spec : KernelSpec
            The kernel specification being filled (changed in place).
        g : callable
            ``g(canonical_name) -> float``: the element's parameter values (SI).
        """
        spec.delay = g("delay")
