"""The yaw damper's stroke and force through a curve transition: the bogie's yaw follows the
track's curvature (a clothoid from straight track into the radius), and the card's model is
driven by the relative yaw of bogie and carbody at the damper's half spacing."""
from __future__ import annotations


import numpy as np

from dampfit.vehicle.contact import VehicleError
from dampfit.vehicle.model import Vehicle, YawDamper


# ---------------------------------------------------------------------------------------------
# curving
# ---------------------------------------------------------------------------------------------
def curve_transition(veh: Vehicle, damper: YawDamper, radius: float, length: float,
                     speed: float, rate: float = 1000.0, hold: float | None = None) -> dict:
    """Drive the yaw damper through a transition into a curve (quasi-static kinematics).

    The bogie's yaw relative to the carbody, psi(t) = (l / R) min(t / T, 1) with T = L / V,
    ramps over the transition and then holds for ``hold`` seconds; each damper's stroke is
    d_y psi(t) and its force comes from the card's nonlinear kernel
    (:func:`dampfit.models.simulation.simulate`), so by-pass valves and friction act.

    Parameters
    ----------
    veh : Vehicle
        The vehicle (l = ``veh.lc``, d_y = ``veh.dy``, n = ``veh.n_dampers``).
    damper : YawDamper
        The card's damper (its model and values are simulated).
    radius : float
        Curve radius R [m].
    length : float
        Transition length L [m].
    speed : float
        Vehicle speed V [m/s].
    rate : float
        Sampling rate of the simulation [Hz].
    hold : float, optional
        Time spent in the full curve after the transition [s]; default T.

    Returns
    -------
    dict
        ``radius_m``, ``transition_m``, ``speed_ms``, ``transition_s`` (T), ``relative_yaw_rad``
        (l / R), ``peak_force_n``, ``mean_force_n`` (mean of ``|F|`` over the transition),
        ``end_force_n`` (at its end), ``peak_stroke_m``, ``peak_yaw_moment_nm`` (n d_y max
        ``|F|``) and ``history`` (``t_s``, ``stroke_m``, ``force_n`` arrays).

    Raises
    ------
    VehicleError
        A radius, length or speed that is not positive.
    """
    from dampfit.models.simulation import simulate

    if radius <= 0 or length <= 0 or speed <= 0:
        raise VehicleError("--curve R,L,V: radius, transition length and speed must be positive")
    T = length / speed
    hold = T if hold is None else hold
    t = np.arange(0.0, T + hold + 0.5 / rate, 1.0 / rate)
    psi = (veh.lc / radius) * np.clip(t / T, 0.0, 1.0)
    x = veh.dy * psi
    F = simulate(damper.model, damper.values, t, x)
    on = t <= T + 1e-12
    i_end = int(np.searchsorted(t, T))
    return {"radius_m": radius, "transition_m": length, "speed_ms": speed,
            "transition_s": T, "relative_yaw_rad": veh.lc / radius,
            "peak_force_n": float(np.max(np.abs(F))),
            "mean_force_n": float(np.mean(np.abs(F[on]))),
            "end_force_n": float(abs(F[min(i_end, len(F) - 1)])),
            "peak_stroke_m": float(np.max(np.abs(x))),
            "peak_yaw_moment_nm": float(veh.n_dampers * veh.dy * np.max(np.abs(F))),
            "history": {"t_s": t, "stroke_m": x, "force_n": F}}


