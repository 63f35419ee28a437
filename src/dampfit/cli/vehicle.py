"""The ``vehicle`` command: hunting stability and curving force of damper cards on a railway
vehicle.  ``register(subparsers)`` adds it to the ``dampfit`` program
(:mod:`dampfit.cli.main`)."""
from __future__ import annotations

import math

from dataclasses import replace
from pathlib import Path

import numpy as np

from dampfit.cli.util import UserError, emit_json, parse_floats, parse_params, resolve_damper, say
from dampfit.common.output import refuse_existing


def _speeds(text: str) -> np.ndarray:
    try:
        a, b, c = (float(v) for v in text.split(":"))
    except ValueError:
        raise UserError(f"--speeds {text!r}: expected START:STOP:STEP in m/s, e.g. 20:160:1")\
            from None
    if not (0 < a < b and c > 0) or (b - a) / c > 5000:
        raise UserError(f"--speeds {text!r}: expected 0 < START < STOP and a STEP giving at "
                        "most 5000 speeds")
    return np.arange(a, b + 0.5 * c, c)


def _nonlinear_speeds(text: str | None, speeds: np.ndarray) -> tuple[float, float, float]:
    if text is None:
        return float(speeds[-1]), float(speeds[0]), 5.0
    try:
        hi, lo, step = (float(v) for v in text.split(":"))
    except ValueError:
        raise UserError(f"--nonlinear-speeds {text!r}: expected HIGH:LOW:STEP in m/s, e.g. "
                        "160:20:5") from None
    if not (0 < lo < hi and step > 0) or (hi - lo) / step > 200:
        raise UserError(f"--nonlinear-speeds {text!r}: expected HIGH > LOW > 0 and a STEP "
                        "giving at most 200 speeds")
    return hi, lo, step


def _ride_speeds(text: str) -> list[float]:
    vals = parse_floats(text, "--ride")
    if any(not (0 < v <= 150 and math.isfinite(v)) for v in vals) or len(vals) > 50:
        raise UserError(f"--ride {text!r}: expected at most 50 speeds in m/s, each above 0 and "
                        "up to 150, e.g. 50,70,83")
    return vals


RIDE_MAP_CONICITY = (0.05, 0.15, 0.25, 0.35, 0.45)
RIDE_MAP_DAMPING = (0.25, 0.5, 1.0, 1.5, 2.0)   # factors on the card's damping at rest


def _ride(veh, damper, speeds, level, with_map):
    """(rows, spectra, map) of ``--ride``: Wz per speed; the spectra of each stable speed
    for the report; with ``--report`` the Wz map over conicity x the damper's linearised
    damping at the highest stable ride speed (5 x 5; none without a damper or a stable
    speed)."""
    from dampfit.vehicle.ride import ride_at, ride_map

    rows, spectra = [], {}
    for v in speeds:
        r = ride_at(veh, v, damper, level, keep_spectra=True)
        sp = r.pop("spectra", None)
        if sp is not None:
            spectra[f"{v:g}"] = sp
        rows.append(r)
    rmap = None
    stable = [v for v, r in zip(speeds, rows) if r["stable"]]
    if with_map and damper is not None and damper.c0 > 0 and stable:
        rmap = ride_map(veh, damper, max(stable), RIDE_MAP_CONICITY,
                        [damper.c0 * x for x in RIDE_MAP_DAMPING], level)
        rmap["axes"] = ("equivalent conicity x the yaw damper's linearised damping c_eq "
                        "(the card's slope at rest times 0.25-2; its series and parallel "
                        "stiffness kept) at the highest --ride speed the vehicle is stable at "
                        "with the card as it is; wz the largest of the three floor positions, "
                        "null where the vehicle hunts")
    return rows, spectra, rmap


def _print_ride(c) -> None:
    lvl = c["ride"][0]["level"]
    print(f"    ride (ERRI B176 {lvl}, floor): V [m/s]  Wz lateral front/mid/rear  "
          "rms lateral [m/s2] front/mid/rear  Wz vertical max  N_MV max")
    for r in c["ride"]:
        if not r["stable"]:
            print(f"      {r['speed_m_per_s']:6.1f}  above the critical speed: the linear "
                  "response is unbounded, no number")
            continue
        ps = r["positions"]
        wv = "-" if r["sperling_wz_vertical"] is None else f"{r['sperling_wz_vertical']:.2f}"
        nmv = "-" if r["n_mv"] is None else f"{r['n_mv']:.2f}"
        print(f"      {r['speed_m_per_s']:6.1f}  "
              + " / ".join(f"{p['sperling_wz_lateral']:.2f}" for p in ps) + "  "
              + " / ".join(f"{p['rms_m_per_s2']:.3f}" for p in ps) + f"  {wv}  {nmv}")
    if any(r["stable"] and r["n_mv"] is None for r in c["ride"]):
        print(f"      N_MV {c['ride'][0]['n_mv_note']}")


def _vehicle_damper(ref: str, params: dict):
    """(label, YawDamper or None, stderr, correlation, varying parameter names)."""
    from dampfit import vehicle as veh_mod

    if ref.lower() == "none":
        return "none", None, {}, {}, []
    d = resolve_damper(ref)
    m, card = d.model, d.card
    values = {**d.values, **{k: v for k, v in params.items() if k in m.params}}
    if card is not None:
        stderr = {k: r.get("stderr") for k, r in card.params.items()}
        names = [k for k, r in card.params.items() if r.get("vary", True)]
        correl = card.correlation
    else:
        stderr, correl = {}, {}
        names = [p.name for p in m.params if p.vary and p.name not in m.measurement_params]
    return d.label, veh_mod.yaw_damper(m, values, d.label), stderr, correl, names


# yaw-damper strokes in unstable running (Vehicle System Dynamics 56(12), 2018: 0.5-2 mm)
HUNTING_STROKE_MM = (0.5, 2.0)


def _validity_notes(ref: str, st) -> list[str]:
    """Where the stability run takes the card outside its validity envelope: the hunting
    frequency, and the strokes of hunting against the amplitudes it was fitted at."""
    if ref.lower() == "none":
        return []
    from dampfit.models.validity import outside

    card = resolve_damper(ref).card
    if card is None or not card.validity:
        return []
    run = {"amplitude_mm": list(HUNTING_STROKE_MM)}
    if st.frequency:
        run["frequency_hz"] = st.frequency
    out = outside(card.validity, run)
    return [m.replace("amplitude", "the hunting stroke", 1) if m.startswith("amplitude")
            else m.replace("frequency", "the hunting frequency", 1) for m in out]


def _kstar_grid_speeds(ref: str, veh, speeds, st) -> list[dict]:
    """``--kstar-grid``: the card linearised on its measured complex-stiffness grid
    (:func:`dampfit.vehicle.kstargrid.grid_speeds`), as JSON rows."""
    from dampfit.vehicle.kstargrid import grid_speeds

    d = resolve_damper(ref)
    grid = (d.card.kstar_grid if d.card is not None else None) or []
    if not grid:
        return [{"note": "the card has no kstar_grid (fit it from measured tests, e.g. the "
                         "yaw-hunting-grid plan)"}]
    return [g.to_dict() for g in grid_speeds(veh, d.model, d.values, grid, speeds,
                                             st.frequency, name=ref)]


def _finite(v: float) -> float | None:
    return v if math.isfinite(v) else None


def _law_of(active, given) -> dict:
    """What the JSON says of a card's actuators beside the number form's force and radius."""
    try:
        float(given)
        return {}
    except ValueError:
        return {"card": str(given), "law": active.kind, "stroke_limit_m": active.stroke_limit,
                **({"gain_n_per_rad": active.gain} if active.kind == "proportional" else {})}


def cmd_vehicle(args) -> int:
    """``dampfit vehicle``: hunting stability and curving force of damper cards on a vehicle.

    For each card (or model with ``--param``, or ``none``): the critical speed over
    ``--speeds`` [m/s] (linear, or the limit-cycle speed at ``--amplitude`` mm), its frequency
    and mode, the unstable ranges, the valve and play notes, the sensitivities to the card and to
    the vehicle's assumptions, the band over the card's standard errors, and with ``--curve
    R_M,TRANSITION_M,SPEED_MS`` the force through a curve transition.  Prints a table unless
    ``--json -``; writes ``--json`` and the HTML ``--report``.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line.

    Returns
    -------
    int
        Exit code 0; bad input (a vehicle, profiles, a flag value, an amplitude beyond the flange
        clearance, a ``--param`` no card has) raises a user error (exit 2).
    """
    import time as _time

    from dampfit import vehicle as rail

    t0 = _time.perf_counter()
    refuse_existing(args.json, args.report and Path(args.report) / "report.html",
                    force=args.force)
    veh = rail.load_vehicle(args.vehicle)
    amp = None if args.amplitude is None else args.amplitude * 1e-3
    tables = None
    if args.profiles or veh.profiles:
        try:
            veh, tables = rail.with_profiles(veh, *(args.profiles or (None, None)),
                                          amplitude=amp)
        except rail.VehicleError as exc:
            raise UserError(f"--profiles: {exc}") from None
    veh = rail.override(veh, args.conicity)
    if args.creep_factor is not None:
        if not 0 < args.creep_factor <= 2:
            raise UserError(f"--creep-factor {args.creep_factor:g}: expected a factor on "
                            "Kalker's coefficients between 0 and 2 (0.6-1.0 is usual)")
        veh = replace(veh, creep_factor=args.creep_factor)
    speeds = _speeds(args.speeds)
    nl_speeds = _nonlinear_speeds(args.nonlinear_speeds, speeds) if args.nonlinear else None
    if args.nonlinear_speeds and not args.nonlinear:
        raise UserError("--nonlinear-speeds: give --nonlinear too")
    try:
        rail.check_amplitude(veh, amp)
    except rail.VehicleError as exc:
        raise UserError(f"--{exc}") from None
    curve = None
    from dampfit.vehicle.steady import parse_curve, steady_curving

    steady_cases = []
    old_form = [c for c in (args.curve or []) if "=" not in c]
    for c in args.curve or []:
        if "=" in c:
            try:
                steady_cases.append(parse_curve(c))
            except rail.VehicleError as exc:
                raise UserError(str(exc)) from None
    active = None
    if args.active_yaw is not None:
        from dampfit.vehicle.steady import ActiveYaw

        try:
            force_kn = float(args.active_yaw)
        except ValueError:
            force_kn = None
        if force_kn is None and not str(args.active_yaw).lower().endswith(".json"):
            raise UserError(f"--active-yaw {args.active_yaw}: expected an actuator force in "
                            "kN or an active damper's card (.json)")
        if force_kn is not None and not (force_kn >= 0 and math.isfinite(force_kn)):
            raise UserError(f"--active-yaw {force_kn:g}: expected an actuator force "
                            "in kN, >= 0")
        if not steady_cases and not args.transient:
            raise UserError("--active-yaw: give the curves too (--curve R=..,h=..,V=.. or "
                            "--transient ...)")
        if force_kn is not None:
            active = ActiveYaw(force_kn * 1e3)
        else:
            from dampfit.models.card import load_card

            try:
                active = ActiveYaw.from_card(load_card(args.active_yaw), veh)
            except rail.VehicleError as exc:
                raise UserError(f"--active-yaw {args.active_yaw}: {exc}") from None
    transients = []
    for c in args.transient or []:
        try:
            transients.append(parse_curve(c, "--transient", reverse=True))
        except rail.VehicleError as exc:
            raise UserError(str(exc)) from None
    if len(old_form) > 1:
        raise UserError("--curve R_M,TRANSITION_M,SPEED_MS (the damper through a transition) "
                        "once only; several curves: --curve R=300,h=100,V=20 --curve ...")
    if old_form:
        vals = parse_floats(old_form[0], "--curve")
        if len(vals) != 3:
            raise UserError("--curve: expected R_M,TRANSITION_M,SPEED_MS or "
                            "R=RADIUS_M,h=CANT_MM,V=SPEED_MS")
        curve = vals
    params = parse_params(args.param)
    ride_speeds = _ride_speeds(args.ride) if args.ride else None
    if args.ride_level != "low" and not args.ride:
        raise UserError("--ride-level: give --ride SPEEDS too")
    if ride_speeds:
        from dampfit.vehicle.ride import check_roll

        try:
            check_roll(veh)
        except rail.VehicleError as exc:
            raise UserError(f"--ride: {exc}") from None
    f11, f22, how = veh.creep()
    kind = ("linear critical speed: the least damped mode's real part crosses zero, the card's "
            "law linearised by its slope at rest (small amplitude)" if amp is None else
            f"harmonic-balance limit-cycle speed: the speed at which a hunting motion of "
            f"{args.amplitude:g} mm wheelset amplitude is neutrally stable with the yaw "
            "damper's law replaced by its describing function at that amplitude (the damper's "
            "nonlinearity alone; contact and suspension linear); not the linear critical speed")
    contact = veh.contact_geometry()["profile"] + f"; conicity {veh.conicity:.4g}"
    cards, histories, used = [], {}, set()
    for ref in args.cards:
        tc = _time.perf_counter()
        label, damper, stderr, correl, names = _vehicle_damper(ref, params)
        st = rail.stability(veh, damper, speeds, amp)
        row = {"card": label, "model": damper.model.name if damper else "none",
               "critical_speed_ms": st.critical_speed, "hunting_frequency_hz": st.frequency,
               "mode": st.mode, "mode_energy_shares": st.shares,
               "c_eq_ns_per_m": st.c_eq,
               "series_stiffness_n_per_m": None if damper is None else damper.k_s,
               "critical_speed_kind": kind,
               "analysis": "linear and nonlinear" if nl_speeds is not None else "linear",
               "contact": contact, "unstable_ranges": st.ranges,
               "damping_ratio": st.zeta, "roots": st.roots, "sensitivity": {},
               "critical_speed_band_ms": None,
               "critical_speed_band_covers": None, "vehicle_sensitivity": [],
               "curving": None}
        notes = []
        if damper is not None and "t_open" in damper.values and st.frequency:
            half = 0.5 / st.frequency
            t_open = damper.values["t_open"]
            notes.append(f"FSD by-pass closed at hunting: half period {half:.3f} s < t_open "
                         f"{t_open:.3g} s" if half < t_open else
                         f"FSD by-pass WOULD OPEN at hunting (half period {half:.3f} s >= t_open "
                         f"{t_open:.3g} s): the closed-valve result overstates the damping")
        if damper is not None and "x_h" in damper.values:
            notes.append(f"position by-pass taken closed: hunting strokes stay below x_h = "
                         f"{1e3 * damper.values['x_h']:.3g} mm")
        if damper is not None and damper.play > 0.0:
            row["series_stiffness_linearised_n_per_m"] = st.k_eq
            notes.append(
                f"free play {damper.play * 1e3:.3g} mm either side: " + (
                    "at small amplitude the damper carries no force, so this is the vehicle "
                    "without yaw dampers; give --amplitude to see it engage" if amp is None else
                    f"at {args.amplitude:g} mm wheelset amplitude the spring with its play "
                    f"acts as {(st.k_eq or 0.0) / 1e6:.3g} MN/m of k_s = "
                    f"{damper.k_s / 1e6:.3g} MN/m" if st.critical_speed else
                    "the spring with its play is linearised at the given amplitude"))
        if damper is not None and "f_max" in damper.values and "tau_act" in damper.values:
            notes.append("the card's actuator is not commanded here: its damper is the passive "
                         "one (an ADD on straight track); --active-yaw CARD.json makes its "
                         "actuators push in the curves")
        row["validity"] = _validity_notes(ref, st)
        notes += row["validity"]
        if getattr(args, "kstar_grid", False) and damper is not None:
            row["kstar_grid"] = _kstar_grid_speeds(ref, veh, speeds, st)
        row["valves"] = notes
        if damper is not None and st.critical_speed:
            row["sensitivity"] = rail.sensitivity(veh, damper, st.critical_speed, names, amp)
            row["critical_speed_band_ms"] = rail.speed_band(st.critical_speed, row["sensitivity"],
                                                         damper, stderr, correl)
            if row["critical_speed_band_ms"]:
                row["critical_speed_band_covers"] = (
                    "+-1 sigma of the card's standard errors only (linear propagation with its "
                    "correlations): " + ", ".join(n for n in row["sensitivity"] if stderr.get(n))
                    + "; the vehicle-side assumptions (creep, conicity, contact angles, d_y, "
                    "series stiffness) are not in it: see vehicle_sensitivity")
        if st.critical_speed:
            row["vehicle_sensitivity"] = rail.vehicle_sensitivity(veh, damper, st.critical_speed,
                                                               amp)
        row["linear_critical_speed_m_per_s"] = (
            st.critical_speed if amp is None else rail.stability(veh, damper, speeds).critical_speed)
        row["nonlinear_critical_speed_m_per_s"] = None
        row["limit_cycle"] = None
        row["nonlinear"] = None
        if nl_speeds is not None:
            bf = rail.bifurcation(veh, damper, *nl_speeds, tables=tables)
            row["nonlinear_critical_speed_m_per_s"] = bf.critical_speed
            row["limit_cycle"] = bf.limit_cycle
            row["nonlinear"] = {**bf.info, "amplitude_at_vn_m": bf.amplitude_at_vn}
            if args.conicity is not None and (tables is not None or veh.profiles):
                row["nonlinear"]["conicity_flag"] = ("--conicity not used: the time "
                                                     "integration takes the contact tables")
        if damper is not None and curve:
            cv = rail.curve_transition(veh, damper, *curve)
            histories[label] = cv.pop("history")
            row["curving"] = cv
        row["transients"] = None
        if transients:
            from dampfit.vehicle.transient import transition_forces

            try:
                row["transients"] = [transition_forces(veh, damper, c.radius, c.cant,
                                                       c.transition, c.speed, c.reverse,
                                                       tables=tables) for c in transients]
                histories.setdefault("transients", {})[label] = [
                    tr.pop("history") for tr in row["transients"]]
                if active is not None:
                    for tr, c in zip(row["transients"], transients):
                        a = transition_forces(veh, damper, c.radius, c.cant, c.transition,
                                              c.speed, c.reverse, tables=tables,
                                              active=active)
                        a.pop("history")
                        tr["active"] = {"force_n": active.force,
                                        "radius_on_m": _finite(active.radius_on),
                                        **_law_of(active, args.active_yaw),
                                        **{k: a[k] for k in ("peak_y11_n", "steady_y11_n",
                                                             "peak_sum_y_n",
                                                             "steady_sum_y1_n")}}
            except rail.VehicleError as exc:
                raise UserError(f"--transient: {exc}") from None
        row["curves"] = None
        if steady_cases:
            try:
                row["curves"] = [steady_curving(veh, damper, c, tables=tables)
                                 for c in steady_cases]
                if active is not None:
                    for cv, c in zip(row["curves"], steady_cases):
                        a = steady_curving(veh, damper, c, tables=tables, active=active)
                        cv["active"] = {"force_n": active.force,
                                        "radius_on_m": _finite(active.radius_on),
                                        **_law_of(active, args.active_yaw),
                                        **{k: a[k] for k in ("wheelsets", "y_over_q_max",
                                                             "sum_y_max_n", "wear_number_n",
                                                             "active_yaw_moment_nm")}}
            except rail.VehicleError as exc:
                raise UserError(f"--curve: {exc}") from None
        row["ride"] = None
        row["ride_map"] = None
        if ride_speeds:
            row["ride"], spectra, row["ride_map"] = _ride(veh, damper, ride_speeds,
                                                          args.ride_level, bool(args.report))
            histories.setdefault("ride", {})[label] = {"spectra": spectra,
                                                       "map": row["ride_map"]}
        row["elapsed_s"] = _time.perf_counter() - tc
        if damper is not None:
            used |= set(params) & set(damper.model.params.names())
        cards.append(row)
    if set(params) - used:
        raise UserError(f"--param {sorted(set(params) - used)[0]}: not a parameter of any of "
                        "the cards given")
    doc = {"vehicle": veh.name, "source": veh.source,
           "assumptions": {**veh.assumptions, "conicity_used": veh.conicity,
                           "amplitude_m": amp,
                           "linearisation": ("describing function of the card's law at the "
                                             f"wheelset amplitude {args.amplitude} mm"
                                             if amp else "the law's slope at rest "
                                             "(small amplitude)"),
                           "creep": {"f11_n": f11, "f22_n": f22, **how}},
           "cards": cards, "elapsed_s": _time.perf_counter() - t0}
    if veh.profile_geometry:
        g = veh.profile_geometry
        doc["assumptions"]["contact_geometry"] = {
            **g, "replaces": "the equivalent circular-arc contact (wheel_profile_radius_m) "
                             "and the vehicle's conicity, r0, b and flange clearance",
            "conicity_from_profiles": g["conicity"],
            "conicity_flag_overrides": args.conicity is not None}
        doc["contact_tables"] = tables.as_dict() if tables is not None else None
    if args.json != "-":
        print(f"vehicle {veh.name}: conicity {veh.conicity:g}, creep f11 = {f11 / 1e6:.2f} MN, "
              f"f22 = {f22 / 1e6:.2f} MN; speeds {speeds[0]:g}-{speeds[-1]:g} m/s"
              + (f"; linearised at {args.amplitude:g} mm wheelset amplitude" if amp else ""))
        if veh.profile_geometry:
            g = veh.profile_geometry
            print(f"contact from the profiles: {g['on_profiles']}: lambda_eq "
                  f"{g['conicity']:.4f}" + (f" (--conicity {args.conicity:g} used)"
                                            if args.conicity is not None else "")
                  + f", eps_g {g['eps_g_per_m']:.2f} 1/m, K_g "
                  f"{g['gravitational_stiffness_n_per_m'] / 1e6:.2f} MN/m, r0 "
                  f"{g['rolling_radius_m'] * 1e3:.2f} mm, flange clearance "
                  + ("-" if g["flange_clearance_m"] is None else
                     f"{g['flange_clearance_m'] * 1e3:.2f} mm"))
        else:
            print(f"contact: {contact}")
        if amp is not None:
            print(f"V_lc: {kind}")
        print(f"{'card':<24} {('V_crit' if amp is None else 'V_lc') + ' [m/s]':>12} "
              f"{'f [Hz]':>7} {'mode':<14} {'band* [m/s]':>15}"
              + ("  curve: peak/mean/end [kN], stroke [mm]" if curve else ""))
        for c in cards:
            vc = "stable" if c["critical_speed_ms"] is None else f"{c['critical_speed_ms']:.1f}"
            fr = "-" if c["hunting_frequency_hz"] is None else f"{c['hunting_frequency_hz']:.2f}"
            band = ("-" if not c["critical_speed_band_ms"] else
                    "{:.1f}-{:.1f}".format(*c["critical_speed_band_ms"]))
            cv = c["curving"]
            tail = (f"  {cv['peak_force_n'] / 1e3:.2f} / {cv['mean_force_n'] / 1e3:.2f} / "
                    f"{cv['end_force_n'] / 1e3:.2f}, {cv['peak_stroke_m'] * 1e3:.1f}" if cv else "")
            print(f"{c['card'][:24]:<24} {vc:>12} {fr:>7} {c['mode'] or '-':<14} {band:>15}{tail}")
            rngs = c["unstable_ranges"]
            if len(rngs) > 1 or (rngs and rngs[0]["to_ms"] is not None):
                print("    unstable: " + "; ".join(
                    (f"from {r['from_ms']:.1f} m/s on" if r["to_ms"] is None else
                     f"{r['from_ms']:.1f}-{r['to_ms']:.1f} m/s") +
                    f" ({r['mode']}, {r['frequency_hz']:.2f} Hz)" for r in rngs) +
                    ("; stable again above {:.1f} m/s".format(rngs[-1]["to_ms"])
                     if rngs[-1]["to_ms"] is not None else ""))
            if c["nonlinear"] is not None:
                vn = c["nonlinear_critical_speed_m_per_s"]
                nl = c["nonlinear"]
                print("    nonlinear (decreasing speed, time integration): v_n = "
                      + ("no limit cycle at the start speed" if vn is None else
                         f"{vn:.1f} m/s, leading wheelset amplitude "
                         f"{nl['amplitude_at_vn_m'] * 1e3:.2f} mm")
                      + f" ({nl['elapsed_s']:.1f} s)")
                if nl.get("note"):
                    print(f"    {nl['note']}")
            for n in c["valves"]:
                print(f"    {n}")
            from dampfit.vehicle.kstargrid import GridSpeed

            for g in c.get("kstar_grid") or []:
                print(f"    kstar grid: {g['note']}" if "note" in g else
                      "    " + GridSpeed.from_dict(g).report())
            for tr in c.get("transients") or []:
                st = tr["steady_y11_n"]
                print(f"    transient R {tr['radius_m']:g} m, h {tr['cant_mm']:g} mm, V "
                      f"{tr['speed_m_per_s']:g} m/s, clothoids {tr['transition_m']:g} m"
                      + (" (S-curve)" if tr["reverse"] else "") + ": Y11 peak "
                      f"{tr['peak_y11_n'] / 1e3:.1f} kN, steady "
                      + ("-" if st is None else f"{st / 1e3:.1f}") + " kN; Sum Y peak "
                      f"{tr['peak_sum_y_n'] / 1e3:.1f} kN; damper force peak "
                      f"{tr['peak_damper_force_n'] / 1e3:.2f} kN")
            if c.get("ride"):
                _print_ride(c)
            for cv in c.get("curves") or []:
                fl = [str(i + 1) for i, w in enumerate(cv["wheelsets"]) if w["flange_contact"]]
                print(f"    curve R {cv['radius_m']:g} m, h {cv['cant_mm']:g} mm, V "
                      f"{cv['speed_m_per_s']:g} m/s (a_q {cv['cant_deficiency_m_per_s2']:+.2f} "
                      f"m/s2): Y/Q {cv['y_over_q_max']:.2f} (Nadal {cv['nadal_limit']:.2f}), "
                      f"Sum Y {cv['sum_y_max_n'] / 1e3:.1f} kN (Prud'homme "
                      f"{cv['prudhomme_limit_n'] / 1e3:.1f}), T gamma "
                      f"{cv['wear_number_n']:.0f} N, flange contact: "
                      + (", ".join(f"wheelset {i}" for i in fl) if fl else "none")
                      + (", yaw moment " + " / ".join(f"{m / 1e3:.2f}" for m in
                                                      cv["yaw_moment_nm"]) + " kN m"
                         if c["model"] != "none" else ""))
                if cv.get("active"):
                    a = cv["active"]
                    print(f"      with active yaw dampers of {a['force_n'] / 1e3:g} kN: Y "
                          "outer wheels " + " / ".join(
                              f"{w['y_outer_n'] / 1e3:.1f}" for w in a["wheelsets"])
                          + " kN (passive " + " / ".join(
                              f"{w['y_outer_n'] / 1e3:.1f}" for w in cv["wheelsets"]) + ")")
            if any(abs(v) >= 5e-4 for v in c["sensitivity"].values()):
                top = sorted(c["sensitivity"].items(), key=lambda kv: -abs(kv[1]))[:3]
                print("    card sensitivity (p/V dV/dp): " +
                      ", ".join(f"{k} {v:+.3f}" for k, v in top))
            for r in c["vehicle_sensitivity"]:
                def _v(x, unit):
                    if x is None:
                        return "none"
                    return f"{x / 1e6:.3g} M" + unit if abs(x) >= 1e4 else f"{x:.3g}"
                sens = "-" if r["sensitivity"] is None else f"{r['sensitivity']:+.3f}"
                ends = ("" if not r["range"] else
                        "  at " + " / ".join(_v(e, "N/m") for e in r["range"]) + ": " +
                        " / ".join("stable" if v is None else f"{v:.1f}"
                                   for v in r["critical_speed_ms"]) + " m/s")
                print(f"    vehicle: {r['name']:<21} {_v(r['value'], 'N/m'):>9}  "
                      f"p/V dV/dp {sens:>7}{ends}")
    if args.json != "-":
        print("* band: the card's standard errors only; the 'vehicle:' lines are the "
              "vehicle-side assumptions (their ranges move the answer far more)")
    emit_json(doc, args.json, args.force)
    if args.report:
        from dampfit.vehicle.report import write_report

        p = write_report(doc, histories, args.report, force=args.force)
        say(args, f"wrote report {p}")
    return 0


def register(sub) -> None:
    """Add ``vehicle`` to the ``dampfit`` subparsers ``sub``."""
    p = sub.add_parser("vehicle", help="hunting stability and curving force of damper cards "
                       "on a vehicle")
    p.add_argument("cards", nargs="+", metavar="CARD",
                   help="damper card (.json), a model name with --param, or 'none'")
    p.add_argument("--param", action="append", metavar="NAME=VALUE",
                   help="parameter of a model given by name (SI)")
    p.add_argument("--vehicle", default="coach-003",
                   help="preset (coach-003, coach-003-s1002, loco-004) or vehicle TOML file")
    p.add_argument("--conicity", type=float, help="equivalent conicity (default: the vehicle's, "
                   "or the profiles'; overrides the profiles' lambda_eq)")
    p.add_argument("--profiles", nargs=2, metavar=("WHEEL", "RAIL"),
                   help="wheel/rail geometry from profiles: s1002, 60e1 or (y, z) point files "
                        "in mm (rail 1:40, gauge 1435 mm, flange backs 1360 mm, or the "
                        "vehicle file's [profiles]); conicity, contact angles, rolling radius "
                        "and flange clearance from the contact tables at --amplitude "
                        "(default 3 mm)")
    p.add_argument("--creep-factor", type=float, metavar="F",
                   help="factor on Kalker's creep coefficients (default: the vehicle's, 1.0 "
                        "for coach-003)")
    p.add_argument("--speeds", default="20:160:1", metavar="START:STOP:STEP",
                   help="speed sweep [m/s]")
    p.add_argument("--amplitude", type=float, metavar="MM",
                   help="linearise the card's law at this wheelset hunting amplitude "
                        "(describing function; default: its slope at rest); the speed given "
                        "is then that of a neutrally stable limit cycle of this amplitude "
                        "(harmonic balance of the damper alone), within the flange clearance")
    p.add_argument("--kstar-grid", action="store_true",
                   help="linearise each card at the hunting frequency and each amplitude of its "
                        "measured complex-stiffness grid (the card's kstar_grid): the linear "
                        "critical speed against the damper's amplitude, measured and model")
    p.add_argument("--nonlinear", action="store_true",
                   help="also the nonlinear critical speed v_n and the bifurcation diagram: "
                        "time integration with the contact tables, saturated creep, flange "
                        "contact and each yaw damper through the card's kernel, by decreasing "
                        "speed (seconds per card)")
    p.add_argument("--nonlinear-speeds", metavar="HIGH:LOW:STEP",
                   help="speeds of the decreasing-speed method [m/s] (default: from the top "
                        "of --speeds down to its bottom in 5 m/s steps; v_n then bisected to "
                        "0.1 m/s)")
    p.add_argument("--curve", action="append", metavar="R=RADIUS_M,h=CANT_MM,V=SPEED_MS",
                   help="quasi-static curving of the whole vehicle in a curve (repeat for "
                        "several): wheel forces Y and Q, Y/Q, Sum Y, wear number, both yaw "
                        "dampers of each bogie through the card; the older form "
                        "R_M,TRANSITION_M,SPEED_MS drives the damper through a transition")
    p.add_argument("--transient", action="append",
                   metavar="R=RADIUS_M,h=CANT_MM,V=SPEED_MS,L=TRANSITION_M[,S=1]",
                   help="time integration of the whole vehicle into and out of a curve "
                        "through clothoids of L (S=1: an S-curve), every yaw damper through "
                        "its kernel: peak and steady Y of the leading outer wheel, Sum Y, "
                        "damper forces (repeat for several)")
    p.add_argument("--active-yaw", metavar="FORCE_KN|CARD.json",
                   help="with --curve or --transient: active yaw dampers (seed 004's ADD) "
                        "beside the card's, one pair per bogie pushing with this force in "
                        "curves under 600 m to turn the bogies in, or with the f_max, "
                        "stroke_limit and actuator_law of an active damper's card (model "
                        "active_yaw); each curve reports the vehicle with them too")
    p.add_argument("--ride", metavar="V1,V2,...",
                   help="ride comfort at these speeds [m/s]: the linear model with carbody "
                        "roll on ERRI B176 alignment and cross-level, the floor's lateral "
                        "acceleration over the bogies and at mid-car, Sperling's Wz; with the "
                        "vehicle's vertical data also the bounce and pitch model, vertical Wz "
                        "and EN 12299's N_MV (with --report: the spectra and a 5 x 5 map of "
                        "lateral Wz over conicity x yaw damping)")
    p.add_argument("--ride-level", choices=("low", "high"), default="low",
                   help="ERRI B176 irregularity level for --ride (default low)")
    p.add_argument("--json", metavar="FILE|-")
    p.add_argument("--report", metavar="DIR", help="HTML report with the pictures")
    p.add_argument("--force", action="store_true", help="overwrite existing outputs")
    p.set_defaults(func=cmd_vehicle)
