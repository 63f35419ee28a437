r"""Curve transitions and S-curves by time integration of the whole vehicle: the 14-DOF
vehicle of :mod:`dampfit.vehicle.nonlinear` (nonlinear contact, saturated creep, flange
spring, every yaw damper through the card's kernel) running along a route of straight
track, clothoids and arcs with cant.

**Route.**  Pieces of given length over which the curvature kappa(s) [1/m] (positive to the
left) and the cant angle phi(s) = h(s) / 1.5 m (positive with the left rail raised) move
linearly from the piece's start to its end value: a straight is kappa = 0, a clothoid a ramp,
an arc constant (:class:`~dampfit.vehicle.track.Route`: the heading and lateral position in
closed form).  The curve outwards is the
side the centrifugal force points to; the cant raises the outer rail.

**Equations** in the track-following frame (each body's y and psi relative to the local
track at its own arc position s_i = s_c + x_i, the carbody's centre moving at s_c = V t):

.. math:: M\ddot q + C_s\dot q + K_s q = F_c(q, \dot q, V, \kappa_w, Q) + F_d
          - \sum_k (k_k g_k D_k + c_k g_k \dot D_k) + F_i

* the suspension deformed by the track's geometry between the bodies it joins
  (:func:`~dampfit.vehicle.assembly.suspension_layout`): D = Y(s_p + L) - Y(s_p) -
  theta(s_p) L for a lateral element, theta(s_p + L) - theta(s_p) for a yaw element (a
  constant curvature gives the quasi-static model's kappa L^2 / 2 and kappa L);
* the inertia of the rotating frame on every body: laterally -m (V^2 kappa(s_i) + g phi(s_i))
  (the cant deficiency), in yaw -I V^2 kappa'(s_i) (the frame's angular acceleration);
* the wheel/rail forces of :func:`~dampfit.vehicle.nonlinear.ws_contact` with the yaw rate
  of each wheelset's tangent, V kappa(s_w), in its longitudinal and spin creepages, and the
  wheel loads carrying the load transfer of the local cant deficiency
  (as :mod:`dampfit.vehicle.steady`);
* each yaw damper's stroke s d_y (psi_b - psi_c + theta(s_b) - theta(s_c)).

The integrator is the nonlinear model's (RK4 at 1 ms, the dampers co-simulated by a
predictor-corrector), the forcing evaluated at the start, middle and end of each step.
**Check**: held long enough in a constant curve, the motion settles on the quasi-static
equilibrium of :func:`~dampfit.vehicle.steady.steady_curving` (tested within 1 %), which is
solved by another route (a root finder on the force balances, the curve's deformation as
e_k kappa, the cant deficiency as m a_q).
"""
from __future__ import annotations

import math

import numpy as np

from dampfit.vehicle.contact import G_ACC, VehicleError
from dampfit.vehicle.assembly import (NQ, IPC, IYC, ipb, ipw, iyb, iyw, suspension_elements,
                                      suspension_layout)
from dampfit.vehicle.model import Vehicle, YawDamper
from dampfit.vehicle.nonlinear import DT, Forcing, VehicleSimulation
from dampfit.vehicle.track import CurveCase, Piece, Route
from dampfit.vehicle.model import load_transfer_per_acceleration



def route_for(radius: float, cant: float, length: float, speed: float, reverse: bool = False,
              arc: float | None = None) -> Route:
    """A curve entered and left by clothoids of ``length``: straight, clothoid into a
    right-hand curve of ``radius`` with ``cant``, an arc long enough to settle (``arc`` [m],
    default max(150 m, 15 s at the speed: the carbody's sway on the secondary suspension
    decays in about 4 s), then either a clothoid back to straight track or,
    ``reverse``, a clothoid of twice the length through straight track into the same curve
    to the left (an S-curve), its arc, and the clothoid out.

    Parameters
    ----------
    radius : float
        R [m] (the first curve turns right).
    cant : float
        h [m], raising the outer rail.
    length : float
        The clothoids' length L [m].
    speed : float
        V [m/s] (for the arc's default length).
    reverse : bool
        An S-curve.
    arc : float, optional
        Length of each arc [m].

    Returns
    -------
    Route
    """
    if not (radius > 0 and length > 0 and speed > 0 and cant >= 0):
        raise VehicleError("a curve needs R, L and V > 0 and a cant h >= 0")
    arc = max(150.0, 15.0 * speed) if arc is None else arc
    k, h = -1.0 / radius, cant
    pieces = [Piece(length, k, h), Piece(arc, k, h)]
    if reverse:
        pieces += [Piece(2 * length, -k, -h), Piece(arc, -k, -h)]
    pieces += [Piece(length, 0.0, 0.0), Piece(40.0, 0.0, 0.0)]
    return Route(pieces, lead_in=40.0)


def run_route(veh: Vehicle, damper: YawDamper | None, route: Route, speed: float,
              tables=None, dt: float = DT, friction: float | None = None,
              active=None) -> dict:
    """The vehicle along ``route`` at ``speed`` from rest on the straight before it.

    Parameters
    ----------
    veh : Vehicle
        The vehicle.
    damper : YawDamper or None
        The yaw dampers' card.
    route : Route
        The track.
    speed : float
        V [m/s].
    tables : ContactTables, optional
        The profiles' contact tables.
    dt : float
        Step [s].
    friction : float, optional
        mu (default the nonlinear model's).
    active : ActiveYaw, optional
        Active yaw dampers beside the card's (:class:`dampfit.vehicle.steady.ActiveYaw`),
        commanded from the bogies' angles at each step.

    Returns
    -------
    dict
        ``t_s``, ``s_m`` (the carbody centre's arc position), ``q`` (the 14 coordinates per
        step), ``y_wheel_n`` (per step the eight wheels' Y, + left: wheelset 1 left, right,
        wheelset 2 ...), ``damper_force_n`` (per step, bogie 1's dampers first), ``kappa``
        (the curvature under the leading wheelset), and the solver's ``info``.

    Raises
    ------
    VehicleError
        A speed that is not positive; the motion diverged.
    """
    from dampfit.vehicle.nonlinear import FRICTION

    if not speed > 0:
        raise VehicleError(f"speed {speed!r} m/s: expected > 0")
    mu = FRICTION if friction is None else friction
    sim = VehicleSimulation(veh, damper, tables=tables, friction=mu, dt=dt)
    xl = veh.lc + veh.a
    s0 = route.start - xl
    n = int(math.ceil((route.end - s0 - xl) / (speed * dt)))
    tg = np.arange(2 * n + 1) * 0.5 * dt
    sc = s0 + speed * tg
    # the bodies' longitudinal positions relative to the carbody centre, per coordinate
    pos = np.zeros(NQ)
    for j, lj in enumerate((veh.lc, -veh.lc)):
        pos[iyb(j)] = pos[ipb(j)] = lj
        for w, aw in enumerate((veh.a, -veh.a)):
            pos[iyw(2 * j + w)] = pos[ipw(2 * j + w)] = lj + aw
    m = 1.0 / sim.minv      # masses and yaw inertias, per coordinate
    fe = np.zeros((len(tg), NQ))
    for i in [IYC] + [iyb(j) for j in range(2)] + [iyw(w) for w in range(4)]:
        si = sc + pos[i]
        fe[:, i] -= m[i] * (speed ** 2 * route.kappa(si) + G_ACC * route.cant_angle(si))
    for i in [IPC] + [ipb(j) for j in range(2)] + [ipw(w) for w in range(4)]:
        fe[:, i] -= m[i] * speed ** 2 * route.dkappa(sc + pos[i])
    for (g, k, c, _ek), (xp, L, kind) in zip(suspension_elements(veh), suspension_layout(veh),
                                               strict=True):
        s1, s2 = sc + xp, sc + xp + L
        th1 = route.heading(s1)
        if kind == "lateral":
            D = route.lateral(s2) - route.lateral(s1) - th1 * L
            Dd = speed * (route.heading(s2) - th1 - route.kappa(s1) * L)
        else:
            D = route.heading(s2) - th1
            Dd = speed * (route.kappa(s2) - route.kappa(s1))
        fe -= np.outer(k * D + c * Dd, g)
    W = 2.0 * veh.wheel_load
    H = load_transfer_per_acceleration(veh)
    ka = np.zeros((len(tg), 4))
    qa = np.zeros((len(tg), 4))
    qb = np.zeros((len(tg), 4))
    for w in range(4):
        sw = sc + pos[iyw(w)]
        ka[:, w] = route.kappa(sw)
        dq = -(speed ** 2 * ka[:, w] + G_ACC * route.cant_angle(sw)) * H
        qa[:, w] = 0.5 * W + dq
        qb[:, w] = 0.5 * W - dq
    if np.any(qa <= 0) or np.any(qb <= 0):
        raise VehicleError(f"at {speed:g} m/s a wheel lifts off (the load transfer of the "
                           "cant deficiency exceeds the static wheel load)")
    off = np.column_stack([route.heading(sc + lj) - route.heading(sc)
                           for lj in (veh.lc, -veh.lc)])
    act = np.zeros(8) if active is None else active.params(veh)
    sim.start(0.0)
    run = sim.run_forced(float(speed), Forcing(fe, ka, qa, qb, off, act, want_y=True))
    done, rec_q, rec_F, rec_Y = run.steps, run.q, run.damper_force, run.y_wheel
    if done < n:
        raise VehicleError(f"at {speed:g} m/s the leading wheelset left 0.1 m: the "
                           "integration diverged")
    t = tg[2::2]
    return {"t_s": t, "s_m": sc[2::2], "q": rec_q, "y_wheel_n": rec_Y, "damper_force_n": rec_F,
            "kappa": ka[2::2, 0],
            "info": {"integrator": f"RK4 at {dt * 1e3:g} ms, dampers co-simulated "
                                   "(predictor-corrector)", "steps": n,
                     "contact": sim.contact.source, "friction": mu}}


def transition_forces(veh: Vehicle, damper: YawDamper | None, case: CurveCase, tables=None,
                      active=None) -> dict:
    """Peak and steady forces of the whole vehicle through a curve entered and left by
    clothoids (or an S-curve, ``reverse``), by time integration (:func:`run_route`).

    Parameters
    ----------
    veh : Vehicle
    damper : YawDamper or None
    case : CurveCase
        R [m], h [m], V [m/s], the clothoids' length L [m] (its ``transition``) and whether
        it is an S-curve (``reverse``: the second curve to the left).
    tables : ContactTables, optional
    active : ActiveYaw, optional
        Active yaw dampers (:func:`run_route`).

    Returns
    -------
    dict
        ``radius_m``, ``cant_mm``, ``transition_m``, ``speed_m_per_s``, ``reverse``,
        ``peak_y11_n`` and ``steady_y11_n`` (the leading wheelset's outer wheel: left in the
        first curve), ``peak_sum_y_n`` (any wheelset) and ``steady_sum_y1_n``,
        ``peak_damper_force_n`` and ``steady_damper_force_n`` (the largest |F|),
        ``peak_lateral_m`` (the leading wheelset), ``steady_y11_reverse_n`` (an S-curve's
        second, left-hand curve: its outer wheel's Y outwards), ``info`` and ``history``
        (every 10 ms: ``t_s``, ``y11_n``, ``sum_y1_n`` and the first damper's
        ``damper_force_n``).  Steady values are the means over the last second the whole
        vehicle is in the arc.
    """
    radius, cant, length, speed = case.radius, case.cant, case.transition, case.speed
    reverse = case.reverse
    route = route_for(radius, cant, length, speed, reverse)
    run = run_route(veh, damper, route, speed, tables=tables, active=active)
    t, Yw, Fd = run["t_s"], run["y_wheel_n"], run["damper_force_n"]
    s_rear = run["s_m"] - veh.lc - veh.a
    s_front = run["s_m"] + veh.lc + veh.a

    def last_second(a, b):
        # the last second the whole vehicle is in the arc from s = a to b
        inside = (s_rear > a) & (s_front < b)
        return inside & (t > (t[inside][-1] - 1.0 if inside.any() else np.inf))

    last = last_second(route.s_b[1], route.s_b[2])
    sumY = Yw[:, 0::2] + Yw[:, 1::2]
    absF = np.abs(Fd) if Fd.size else np.zeros((len(t), 1))
    out = {"radius_m": radius, "cant_mm": cant * 1e3, "transition_m": length,
           "speed_m_per_s": speed, "reverse": reverse,
           "peak_y11_n": float(np.max(np.abs(Yw[:, 0]))),
           "steady_y11_n": float(np.mean(Yw[last, 0])) if last.any() else None,
           "peak_sum_y_n": float(np.max(np.abs(sumY))),
           "steady_sum_y1_n": float(np.mean(sumY[last, 0])) if last.any() else None,
           "peak_damper_force_n": float(np.max(absF)),
           "steady_damper_force_n": float(np.max(np.mean(absF[last], axis=0)))
           if last.any() else None,
           "peak_lateral_m": float(np.max(np.abs(run["q"][:, iyw(0)]))),
           "steady_y11_reverse_n": None, "info": run["info"],
           # every 10th step (10 ms): for the report's figure, taken out of the JSON
           "history": {"t_s": t[::10], "y11_n": Yw[::10, 0], "sum_y1_n": sumY[::10, 0],
                       "damper_force_n": (Fd[::10, 0] if Fd.size else np.zeros(len(t[::10])))}}
    if reverse:
        # the left-hand curve's outer wheel is the right one: its Y outwards is -Y_R
        last2 = last_second(route.s_b[3], route.s_b[4])
        out["steady_y11_reverse_n"] = float(-np.mean(Yw[last2, 1])) if last2.any() else None
    return out
