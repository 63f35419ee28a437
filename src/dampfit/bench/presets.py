"""Preset programmes: the seed papers' published cycle tables and a full yaw-damper campaign.

Published tables are rebuilt from the amplitude and frequency the papers print; the peak
velocity v = 2 pi f A then rounds to the printed value too.  (Building them from amplitude and
velocity instead would not reproduce every printed frequency: the iFSD paper prints 4.78 mm for
30 mm/s at 1 Hz, where 30 / 2 pi = 4.775, and the PDYD paper 0.096 Hz for 30 mm/s at 50 mm,
where the quotient is 0.0955.)  Each preset keeps the printed table in ``Plan.printed`` so that
the tests can compare digit by digit.
"""
from __future__ import annotations

from dampfit.bench.plan import Cycle, Plan, PlanError, TestSpec

MM = 1e-3


def _t(name, A_mm=None, f=None, v_mms=None, group="", exposes=(), **kw) -> TestSpec:
    cyc = Cycle.of(amplitude=None if A_mm is None else A_mm * MM, frequency=f,
                   velocity=None if v_mms is None else v_mms * MM, where=f"test {name!r}")
    return TestSpec(name=name, cycle=cyc, group=group, exposes=tuple(exposes), **kw)


def ifsd_paper() -> Plan:
    """Seed 000 (iFSD yaw damper), Figure 1 table: constant-stroke cycles (2.5 mm and 25 mm at
    10/30/100 mm/s) and constant-speed cycles (30 mm/s at 0.5/1/2/3 Hz)."""
    printed = (  # (group, speed mm/s, frequency Hz, stroke mm) as printed
        ("short stroke", "10", "0.637", "2.5"), ("short stroke", "30", "1.91", "2.5"),
        ("short stroke", "100", "6.37", "2.5"),
        ("large stroke", "10", "0.064", "25"), ("large stroke", "30", "0.191", "25"),
        ("large stroke", "100", "0.637", "25"),
        ("constant speed", "30", "0.5", "9.55"), ("constant speed", "30", "1", "4.78"),
        ("constant speed", "30", "2", "2.39"), ("constant speed", "30", "3", "1.59"),
    )
    tests = []
    for group, v, f, a in printed:
        slug = {"short stroke": "short", "large stroke": "large", "constant speed": "speed"}[group]
        name = f"{slug}-{v}mms" if slug != "speed" else f"speed-{f}hz"
        exp = ("fsd_bypass",) if (float(a) >= 9 or (group == "short stroke" and v == "10")) else ()
        tests.append(_t(name, A_mm=float(a), f=float(f), group=group, exposes=exp))
    return Plan("ifsd-paper", tuple(tests), pause=5.0,
                description="iFSD paper characterisation cycles (large/short stroke, constant "
                            "speed)", source="seed 000, Figure 1", printed=printed)


def pdyd_paper() -> Plan:
    """Seed 001 (position-dependent yaw damper), Table 1: 50 mm and 2.5 mm at 10/30/100 mm/s."""
    printed = (  # (peak speed mm/s, high-amplitude stroke mm, f Hz, low-amplitude stroke, f)
        ("10", "50", "0.032", "2.5", "0.637"), ("30", "50", "0.096", "2.5", "1.91"),
        ("100", "50", "0.318", "2.5", "6.37"),
    )
    tests = []
    for v, a_hi, f_hi, _a_lo, _f_lo in printed:
        tests.append(_t(f"high-{v}mms", A_mm=float(a_hi), f=float(f_hi), group="high amplitude",
                        exposes=("position_bypass",)))
    for v, _a_hi, _f_hi, a_lo, f_lo in printed:
        tests.append(_t(f"low-{v}mms", A_mm=float(a_lo), f=float(f_lo), group="low amplitude"))
    return Plan("pdyd-paper", tuple(tests), pause=5.0,
                description="PDYD paper characterisation cycles (x_H = 40 mm)",
                source="seed 001, Table 1", printed=printed)


def crh380b_4hz() -> Plan:
    """Seed 002, Table 1: the CRH380B yaw damper at 4 Hz, 10 to 60 mm/s (TB/T 1481)."""
    printed = tuple(str(v) for v in (10, 20, 30, 40, 50, 60))
    tests = tuple(_t(f"4hz-{v}mms", f=4.0, v_mms=float(v), group="4 Hz ladder",
                     exposes=("blow_off", "asymmetry"), cycles=5) for v in printed)
    return Plan("crh380b-4hz", tests, pause=2.0,
                description="4 Hz velocity ladder of the CRH380B yaw damper",
                source="seed 002, Table 1", printed=printed)


def en13802_routine() -> Plan:
    """A routine acceptance test in the manner of EN 13802: the peak-velocity ladder at one
    stroke (25 mm: 10 to 300 mm/s, rebound and compression read at mid-stroke) and two
    small-amplitude dynamic-stiffness points (1 mm at 2 and 6 Hz)."""
    ladder = (10, 30, 60, 100, 150, 200, 300)
    tests = [_t(f"ladder-{v}mms", A_mm=25, v_mms=float(v), group="velocity ladder, 25 mm",
                exposes=("blow_off", "asymmetry"), cycles=3, ramp_cycles=0.5) for v in ladder]
    tests += [_t(f"stiffness-{f}hz", A_mm=1, f=float(f), group="dynamic stiffness, 1 mm",
                 exposes=("series_stiffness",), cycles=5) for f in (2, 6)]
    return Plan("en13802-routine", tuple(tests), pause=2.0,
                description="routine acceptance: velocity ladder at 25 mm + dynamic stiffness "
                            "at 1 mm",
                source="dampfit routine in the manner of EN 13802 (characteristic at peak "
                       "velocity, mid-stroke reading)")


def yaw_damper_full() -> Plan:
    """A campaign that exposes every effect of the catalogue (ARCHITECTURE.md section 5)."""
    T = []
    # A. small-stroke velocity ladder: blow-off, asymmetry; the fast ones carry k_s
    for v, exp in ((10, ("asymmetry", "fsd_bypass")), (30, ("asymmetry", "blow_off")),
                   (60, ("blow_off", "series_stiffness", "stiffness_asymmetry")),
                   (100, ("blow_off", "series_stiffness", "stiffness_asymmetry"))):
        T.append(_t(f"small-{v}mms", A_mm=2.5, v_mms=v, group="small-stroke ladder",
                    exposes=exp))
    # B. large-stroke ladder: FSD by-pass in the slow strokes, friction, gas spring
    T.append(_t("large-10mms", A_mm=25, v_mms=10, group="large-stroke ladder",
                exposes=("fsd_bypass", "friction", "gas_spring"), cycles=2, ramp_cycles=0.5))
    T.append(_t("large-30mms", A_mm=25, v_mms=30, group="large-stroke ladder",
                exposes=("fsd_bypass", "friction", "gas_spring"), cycles=2))
    T.append(_t("large-100mms", A_mm=25, v_mms=100, group="large-stroke ladder",
                exposes=("blow_off", "asymmetry", "fsd_bypass")))
    # C. constant-speed frequency sweep: the FSD time threshold, channel delay
    for f, exp in ((0.5, ("fsd_bypass",)), (1.0, ("fsd_bypass",)), (2.0, ("fsd_bypass",)),
                   (3.0, ("fsd_bypass", "channel_delay")),
                   (6.0, ("series_stiffness", "channel_delay"))):
        T.append(_t(f"speed30-{f:g}hz", f=f, v_mms=30, group="constant-speed sweep",
                    exposes=exp))
    # D. small fast cycles: series stiffness (and its asymmetry), inertia, delay, free play
    T.append(_t("fast-1mm-10hz", A_mm=1.0, f=10.0, group="high frequency", cycles=5,
                exposes=("series_stiffness", "stiffness_asymmetry", "inertia", "channel_delay")))
    T.append(_t("fast-0.5mm-20hz", A_mm=0.5, f=20.0, group="high frequency", cycles=8,
                exposes=("inertia", "backlash", "series_stiffness", "channel_delay")))
    # E. strokes above and below a 40 mm position by-pass
    T.append(_t("stroke-50mm", A_mm=50, v_mms=30, group="position", cycles=2, ramp_cycles=0.5,
                exposes=("position_bypass", "gas_spring", "friction")))
    T.append(_t("stroke-35mm", A_mm=35, v_mms=30, group="position", cycles=2, ramp_cycles=0.5,
                exposes=("position_bypass", "gas_spring")))
    # F. a long hot run: thermal fade
    T.append(_t("thermal-150mms", A_mm=25, v_mms=150, group="thermal", cycles=40,
                exposes=("thermal_fade",)))
    return Plan("yaw-damper-full", tuple(T), pause=2.0,
                description="full yaw-damper characterisation: every effect of the catalogue",
                source="dampfit recommendation built on EN 13802 and seeds 000-002")


def yaw_hunting_grid() -> Plan:
    """The complex-stiffness grid at hunting amplitudes: 0.25, 0.5, 1 and 2 mm at 1, 2, 4, 6,
    10 and 15 Hz (a yaw damper strokes 0.5-2 mm in unstable running, at the hunting
    frequency: Vehicle System Dynamics 56(12), 2018), where entrapped air, the end mounts and
    leakage set K*; the standard programmes stay at larger strokes.  Each point 10 cycles
    (20 at 10 Hz and above).  A rig's limits (stroke, speed, force) are the plan's check."""
    tests = []
    for a in (0.25, 0.5, 1.0, 2.0):
        for f in (1.0, 2.0, 4.0, 6.0, 10.0, 15.0):
            tests.append(_t(f"kstar-{a:g}mm-{f:g}hz", A_mm=a, f=f,
                            group=f"complex stiffness, {a:g} mm",
                            exposes=("series_stiffness", "backlash", "inertia",
                                     "channel_delay"),
                            cycles=20 if f >= 10 else 10))
    return Plan("yaw-hunting-grid", tuple(tests), pause=1.0,
                description="complex-stiffness grid at hunting amplitudes: 0.25-2 mm at "
                            "1-15 Hz",
                source="dampfit, for the card's kstar_grid (issue 38): hunting strokes of "
                       "0.5-2 mm, VSD 56(12) 2018")


PRESETS = {
    "ifsd-paper": ifsd_paper,
    "pdyd-paper": pdyd_paper,
    "crh380b-4hz": crh380b_4hz,
    "yaw-damper-full": yaw_damper_full,
    "en13802-routine": en13802_routine,
    "yaw-hunting-grid": yaw_hunting_grid,
}


def preset(name: str) -> Plan:
    """A preset plan by name (``dampfit plan --list``).

    Examples
    --------
    >>> from dampfit.bench.presets import preset
    >>> plan = preset("yaw-hunting-grid")
    >>> len(plan.tests), plan.tests[0].name
    (24, 'kstar-0.25mm-1hz')

    Parameters
    ----------
    name : str
        ``ifsd-paper``, ``pdyd-paper``, ``crh380b-4hz``, ``yaw-damper-full`` or
        ``en13802-routine``.

    Returns
    -------
    Plan

    Raises
    ------
    PlanError
        For an unknown name, listing the presets.
    """
    try:
        return PRESETS[name]()
    except KeyError:
        raise PlanError(f"unknown preset {name!r}; presets: {', '.join(PRESETS)}") from None


def from_lists(amplitudes_mm=None, frequencies_hz=None, velocities_mms=None, name="custom",
               **test_kw) -> Plan:
    """A programme from flags: a constant-amplitude velocity ladder (amplitudes x velocities),
    a constant-velocity frequency sweep (velocities x frequencies) or amplitude x frequency."""
    lists = {"amplitude": amplitudes_mm, "frequency": frequencies_hz, "velocity": velocities_mms}
    given = [k for k, v in lists.items() if v]
    if len(given) != 2:
        raise PlanError("give exactly two of --amplitude, --frequency and --velocity "
                        f"(got {', '.join('--' + g for g in given) or 'none'})")
    a, b = given
    tests = []
    for va in lists[a]:
        for vb in lists[b]:
            kw = {a: va, b: vb}
            label = "-".join(f"{_fmt(kw[k])}{_UNIT[k]}" for k in (a, b))
            tests.append(_t(label, A_mm=kw.get("amplitude"), f=kw.get("frequency"),
                            v_mms=kw.get("velocity"), group=f"{a} x {b}", **test_kw))
    return Plan(name, tuple(tests))


_UNIT = {"amplitude": "mm", "frequency": "hz", "velocity": "mms"}


def _fmt(v: float) -> str:
    return f"{v:g}"


def printed_decimals(s: str) -> int:
    """Number of decimals a value is printed with in a paper's table (``"0.637"`` -> 3).

    Parameters
    ----------
    s : str
        The value as printed.

    Returns
    -------
    int
    """
    return len(s.split(".")[1]) if "." in s else 0


def round_as_printed(value: float, printed: str) -> float:
    """A computed value rounded to the decimals of its printed counterpart.

    Parameters
    ----------
    value : float
        The computed value (in the table's unit).
    printed : str
        The value as the paper prints it.

    Returns
    -------
    float
    """
    return round(value, printed_decimals(printed))


__all__ = ["PRESETS", "from_lists", "preset", "round_as_printed"]
