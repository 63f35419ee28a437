"""A purchaser's specification of a damper (EN 13802 style): its schema, loading and the test
programme it needs.

A specification (TOML, units in the key names; docs/spec.md) holds characteristic points —
peak velocity, optional stroke, nominal rebound and compression force, a tolerance in % with an
absolute floor — optional dynamic-stiffness points (frequency, amplitude, |K*| and loss angle
bands, or K' and K''), optional limits on the fitted card's parameters, and the test
temperature with its band.  The verdict against it is :mod:`dampfit.acceptance.verdict`.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path


from dampfit.common.errors import InputError
from dampfit.bench.plan import PlanError
from dampfit.common import tomlcheck


DEFAULT_STROKE_MM = 25.0  # stroke of a planned or simulated point that gives none


class SpecError(InputError):
    """A specification file that cannot be used.

    The message names the file, the table and the key, and says what was expected.
    """


@dataclass(frozen=True)
class Point:
    """One characteristic point of a specification: the nominal force at a peak velocity.

    The file's ``[[point]]`` table, read in SI (``velocity_mms`` and ``stroke_mm`` divided by
    1000, ``*_kn`` times 1000).  The band of a nominal force ``F`` is
    ``F +- max(|F| tolerance_pct / 100, floor)``.

    Parameters
    ----------
    velocity : float
        Peak piston velocity [m/s].
    stroke : float or None
        Sine amplitude [m]; ``None``: a test of any stroke matches.
    rebound : float or None
        Nominal rebound force [N] (positive); ``None``: not specified.
    compression : float or None
        Nominal compression force [N] (its magnitude); ``None``: not specified.
    tolerance_pct : float
        Tolerance [%] of the nominal force.
    floor : float
        Smallest half-width of the band [N].
    """
    velocity: float                 # m/s
    stroke: float | None            # m (amplitude); None: any
    rebound: float | None           # N (nominal, positive)
    compression: float | None       # N (magnitude)
    tolerance_pct: float
    floor: float                    # N


@dataclass(frozen=True)
class StiffnessPoint:
    """One dynamic-stiffness point of a specification (a ``[[stiffness]]`` table, in SI).

    The complex stiffness of the first harmonic is ``K* = K' + i K''``; the loss angle is
    ``atan(K''/K')``.  ``kstar``, ``k_storage`` and ``k_loss`` share the band
    ``+- kstar_tol_pct`` %; the loss angle has a band of ``+- loss_angle_tol`` degrees.

    Parameters
    ----------
    frequency : float
        Test frequency [Hz].
    amplitude : float
        Sine amplitude [m].
    kstar : float or None
        Nominal ``|K*|`` [N/m].
    kstar_tol_pct : float
        Tolerance [%] of ``|K*|``, ``K'`` and ``K''``.
    loss_angle : float or None
        Nominal loss angle [deg].
    loss_angle_tol : float
        Tolerance of the loss angle [deg].
    k_storage : float or None
        Nominal storage stiffness ``K'`` [N/m].
    k_loss : float or None
        Nominal loss stiffness ``K''`` [N/m].
    """
    frequency: float                # Hz
    amplitude: float                # m
    kstar: float | None = None      # |K*| N/m
    kstar_tol_pct: float = 20.0
    loss_angle: float | None = None  # deg
    loss_angle_tol: float = 10.0    # deg
    k_storage: float | None = None
    k_loss: float | None = None


@dataclass(frozen=True)
class Spec:
    """A purchaser's specification of a damper, as :func:`load_spec` reads it (SI units).

    Parameters
    ----------
    name : str
        Its name (the file's ``name``, else the file's stem).
    points : tuple of Point
        The characteristic points.
    stiffness : tuple of StiffnessPoint
        The dynamic-stiffness points.
    card_limits : dict
        Parameter name -> ``(min, max)`` [SI] allowed for the fitted card; either may be
        ``None`` (no bound).
    temperature : float or None
        Nominal test temperature [K]; ``None``: not checked.
    temperature_band : float
        Allowed deviation of a test's mean temperature from ``temperature`` [K].
    source : str
        The file it was read from.
    """
    name: str
    points: tuple[Point, ...]
    stiffness: tuple[StiffnessPoint, ...] = ()
    card_limits: dict = field(default_factory=dict)   # param -> (min, max) SI
    temperature: float | None = None                  # K
    temperature_band: float = 5.0                     # K
    source: str = ""


_show = tomlcheck.show


# the largest value a key may take: beyond anything a damper bench tests (docs/spec.md)
_MAX = {"velocity_mms": 20e3, "stroke_mm": 2e3, "rebound_kn": 1e4, "compression_kn": 1e4,
        "tolerance_pct": 1e3, "tolerance_floor_kn": 1e4, "frequency_hz": 1e3,
        "amplitude_mm": 2e3, "kstar_kn_per_mm": 1e6, "k_storage_kn_per_mm": 1e6,
        "k_loss_kn_per_mm": 1e6, "kstar_tolerance_pct": 1e3, "loss_angle_deg": 90.0,
        "loss_angle_tolerance_deg": 90.0, "nominal_c": 1e3, "band_k": 1e3}


def _num(where, table, key, required=True, default=None, positive=True, above=None):
    if key not in table:
        if required:
            raise SpecError(f"{where}: missing {key}")
        return default
    return tomlcheck.number(table[key], where, key, SpecError, positive=positive, above=above,
                            maximum=_MAX.get(key), beyond="beyond any damper test")


_TOP_KEYS = {"name", "temperature", "point", "stiffness", "card"}
_TEMP_KEYS = {"nominal_c", "band_k"}
_POINT_KEYS = {"velocity_mms", "stroke_mm", "rebound_kn", "compression_kn", "tolerance_pct",
               "tolerance_floor_kn"}
_STIFF_KEYS = {"frequency_hz", "amplitude_mm", "kstar_kn_per_mm", "kstar_tolerance_pct",
               "loss_angle_deg", "loss_angle_tolerance_deg", "k_storage_kn_per_mm",
               "k_loss_kn_per_mm"}


def _unknown(where: str, table: dict, keys: set) -> None:
    bad = set(table) - keys
    if bad:
        raise SpecError(f"{where}: unknown key {sorted(bad)[0]!r}; keys: "
                        f"{', '.join(sorted(keys))}")


def _table(p: Path, doc: dict, name: str, keys: set) -> dict:
    """The [name] table (empty when absent), refusing keys it does not know."""
    t = doc.get(name, {})
    if not isinstance(t, dict):
        raise SpecError(f"{p}: {name} = {_show(t)}: expected a [{name}] table")
    if keys:
        _unknown(f"{p}: [{name}]", t, keys)
    return t


def _tables(p: Path, doc: dict, name: str, keys: set):
    """(where, table) of each [[name]], refusing keys it does not know."""
    ts = doc.get(name, [])
    if not isinstance(ts, list):
        raise SpecError(f"{p}: {name} = {_show(ts)}: expected [[{name}]] tables")
    for i, t in enumerate(ts, 1):
        where = f"{p}: [[{name}]] {i}"
        if not isinstance(t, dict):
            raise SpecError(f"{where}: {_show(t)}: expected a table of keys")
        _unknown(where, t, keys)
        yield where, t


def load_spec(path) -> Spec:
    """Read a specification file (TOML, units in the key names; docs/spec.md).

    Keys in ``mm``, ``mm/s``, ``kN`` and ``kN/mm`` are converted to SI; the temperature in
    degrees Celsius to kelvin.  Defaults: ``tolerance_pct`` 10, ``tolerance_floor_kn`` 0,
    ``kstar_tolerance_pct`` 20, ``loss_angle_tolerance_deg`` 10, ``band_k`` 5.

    Parameters
    ----------
    path : str or pathlib.Path
        The specification file.

    Returns
    -------
    Spec
        The specification.

    Raises
    ------
    SpecError
        Naming the file, the table and the key: the file is missing, not UTF-8, not TOML or
        nested too deeply; a key is unknown; a value is not a finite number, not positive, or
        beyond any damper test; a point has neither rebound nor compression force; a stiffness
        point has no quantity; there is no point at all; a ``[card]`` key is not
        ``NAME_min``/``NAME_max`` or its band is empty.
    """
    p = Path(path)
    doc = tomlcheck.read(p, SpecError, "specification file")
    _unknown(str(p), doc, _TOP_KEYS)
    name = doc.get("name", p.stem)
    if not isinstance(name, str):
        raise SpecError(f"{p}: name = {_show(name)}: expected a string")
    pts = []
    for where, t in _tables(p, doc, "point", _POINT_KEYS):
        reb = _num(where, t, "rebound_kn", False)
        com = _num(where, t, "compression_kn", False)
        if reb is None and com is None:
            raise SpecError(f"{where}: needs rebound_kn or compression_kn")
        stroke = _num(where, t, "stroke_mm", False)
        floor = _num(where, t, "tolerance_floor_kn", False, 0.0, positive=False)
        if floor < 0:
            raise SpecError(f"{where}: tolerance_floor_kn = {floor:g}: must be 0 or more")
        pts.append(Point(_num(where, t, "velocity_mms") * 1e-3,
                         None if stroke is None else stroke * 1e-3,
                         None if reb is None else reb * 1e3, None if com is None else com * 1e3,
                         _num(where, t, "tolerance_pct", False, 10.0),
                         floor * 1e3))
    stiff = []
    for where, t in _tables(p, doc, "stiffness", _STIFF_KEYS):
        k = _num(where, t, "kstar_kn_per_mm", False)
        ks = _num(where, t, "k_storage_kn_per_mm", False)
        kl = _num(where, t, "k_loss_kn_per_mm", False)
        la = _num(where, t, "loss_angle_deg", False)
        if k is None and ks is None and kl is None and la is None:
            raise SpecError(f"{where}: needs kstar_kn_per_mm, loss_angle_deg, "
                            "k_storage_kn_per_mm or k_loss_kn_per_mm")
        stiff.append(StiffnessPoint(_num(where, t, "frequency_hz"),
                                    _num(where, t, "amplitude_mm") * 1e-3,
                                    None if k is None else k * 1e6,
                                    _num(where, t, "kstar_tolerance_pct", False, 20.0), la,
                                    _num(where, t, "loss_angle_tolerance_deg", False, 10.0),
                                    None if ks is None else ks * 1e6,
                                    None if kl is None else kl * 1e6))
    if not pts and not stiff:
        raise SpecError(f"{p}: no [[point]] and no [[stiffness]]: nothing to accept against")
    limits = {}
    card = _table(p, doc, "card", set())
    for key in card:
        for suffix in ("_min", "_max"):
            if key.endswith(suffix) or f"{suffix}_" in key:
                name_ = key.split(suffix)[0]
                lo, hi = limits.get(name_, (None, None))
                val = _num(f"{p}: [card]", card, key, positive=False)
                limits[name_] = (val, hi) if suffix == "_min" else (lo, val)
                break
        else:
            raise SpecError(f"{p}: [card] {key}: expected NAME_min or NAME_max (SI), e.g. "
                            "k_s_min = 5e6")
    for name_, (lo, hi) in limits.items():
        if lo is not None and hi is not None and lo > hi:
            raise SpecError(f"{p}: [card] {name_}_min = {lo:g} > {name_}_max = {hi:g}: no "
                            "value can pass")
    temp = _table(p, doc, "temperature", _TEMP_KEYS)
    t_c = _num(f"{p}: [temperature]", temp, "nominal_c", False, positive=False, above=-273.15)
    return Spec(name, tuple(pts), tuple(stiff), limits,
                None if t_c is None else t_c + 273.15,
                _num(f"{p}: [temperature]", temp, "band_k", False, 5.0), str(p))


def plan_for(spec: Spec, cycles: int = 5):
    """The test programme a specification needs.

    One sine per distinct (stroke, peak velocity) of the characteristic points, of the point's
    stroke or ``DEFAULT_STROKE_MM`` (25 mm), and one per stiffness point at its amplitude and
    frequency.

    Parameters
    ----------
    spec : Spec
        The specification.
    cycles : int
        Cycles of each test.

    Returns
    -------
    dampfit.bench.plan.Plan
        The plan, named ``spec:<name>``.

    Raises
    ------
    SpecError
        A test the bench cannot run (its rate, its frequency), with the specification named.
    """
    try:
        return _plan_for(spec, cycles)
    except PlanError as exc:  # a test the bench cannot run (its rate, its frequency...)
        if isinstance(exc, SpecError):
            raise
        raise SpecError(f"{spec.source or spec.name}: the tests it needs: {exc}") from None


def _plan_for(spec: Spec, cycles: int):
    from dampfit.bench.plan import Cycle, Plan, TestSpec

    tests, seen = [], set()
    for pt in spec.points:
        A = pt.stroke or DEFAULT_STROKE_MM * 1e-3
        key = (round(A, 6), round(pt.velocity, 6))
        if key in seen:
            continue
        seen.add(key)
        tests.append(TestSpec(name=f"v{pt.velocity * 1e3:g}mms-A{A * 1e3:g}mm",
                              cycle=Cycle.of(amplitude=A, velocity=pt.velocity),
                              group="characteristic", cycles=cycles,
                              exposes=("asymmetry", "blow_off")))
    for sp in spec.stiffness:
        tests.append(TestSpec(name=f"K-{sp.frequency:g}Hz-A{sp.amplitude * 1e3:g}mm",
                              cycle=Cycle.of(amplitude=sp.amplitude, frequency=sp.frequency),
                              group="dynamic stiffness", cycles=cycles,
                              exposes=("series_stiffness",)))
    return Plan(f"spec:{spec.name}", tuple(tests), description=f"the tests {spec.name} needs",
                source=spec.source)
