r"""The yaw dampers' strokes and forces through a curve transition, from the track's geometry.

**Track.**  Straight track, then a clothoid of length L whose curvature rises linearly to
1 / R, then the full curve; heading theta(s) = int kappa ds and lateral position
Y(s) = int theta ds in a fixed frame (small angles), in closed form per piece
(:class:`dampfit.vehicle.track.Route`).

**Kinematics** (the bogie pivots on the track centreline, each bogie frame along the track's
tangent at its pivot, the carbody the chord between the two pivots, 2 l apart):

.. math:: \psi_{rel,j}(t) = \theta(s_j) - \frac{Y(s_1) - Y(s_2)}{2 l},\qquad
          s_{1,2} = V t \mp \ldots

the pivots at s_1 (leading) and s_2 = s_1 - 2 l.  In the full curve psi_rel = l / R for both
bogies; a transition shorter than 2 l is not one ramp: the leading bogie turns while the
carbody, whose rear pivot is still on straight track, turns by half as much, and the relative
yaw builds over the time the vehicle needs to bring both pivots into the curve.

**Dampers.**  Each bogie's ``n`` dampers (left s = +1, right s = -1, at d_y) stroke by
s d_y psi_rel,j; each is driven through the card's **nonlinear** kernel from rest (so
by-passes, friction, free play and an asymmetric law act), the vehicle running on through the
full curve for ``hold`` seconds after the rear pivot left the transition.  The bogie's yaw
moment is -d_y sum s F (for a pair: d_y (|F_extended| + |F_compressed|) when the two push
the same way).  Peak values over the whole run, the mean of |F| over the leading bogie's
transition, and the **steady** force at the end of the hold (a Maxwell card relaxes towards
none; a card with a static stiffness keeps one, and the result says so).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from dampfit.vehicle.contact import VehicleError
from dampfit.vehicle.model import Vehicle, YawDamper
from dampfit.vehicle.track import Piece, Route


def track_geometry(s, radius: float, length: float):
    """Heading theta [rad] and lateral position Y [m] of a straight-clothoid-curve track at
    arc length s [m] (0 the start of the transition), small angles.

    Parameters
    ----------
    s : array_like
        Arc length [m].
    radius : float
        Curve radius R [m].
    length : float
        Transition (clothoid) length L [m].

    Returns
    -------
    tuple of ndarray
        (theta, Y).
    """
    route = Route([Piece(length, 1.0 / radius, 0.0)])
    return route.heading(s), route.lateral(s)


@dataclass
class CurveTransition:
    """The yaw dampers driven through a transition into a curve (:func:`curve_transition`).

    Attributes
    ----------
    radius_m, transition_m, speed_ms, transition_s : float
        The curve's radius [m], the transition's length [m], the speed [m/s] and L / V [s].
    relative_yaw_rad, peak_relative_yaw_rad : float
        The bogie's yaw relative to the carbody in the full curve (l / R) and its peak [rad].
    peak_force_n : float
        The largest |force| of any damper [N].
    mean_force_n : float
        The mean |force| of the leading bogie's dampers over its transition [N].
    end_force_n : float
        The largest |force| at the end of the hold: the steady curve [N].
    transition_end_force_n : float
        The leading bogie's largest |force| as it leaves the transition [N].
    peak_stroke_m : float
        The largest stroke [m].
    peak_yaw_moment_nm, steady_yaw_moment_nm : float
        The larger bogie's peak and steady yaw moment of the dampers [N m].
    dampers : list of dict
        Per bogie and side: ``bogie``, ``side``, ``peak_force_n``, ``end_force_n`` [N].
    note : str
        Whether the dampers relax in the steady curve, in words.
    history : dict
        ``t_s``, ``stroke_m`` and ``force_n`` of the leading bogie's left damper and the
        leading bogie's ``yaw_moment_nm`` (arrays; not in :meth:`to_dict`).
    """

    radius_m: float
    transition_m: float
    speed_ms: float
    transition_s: float
    relative_yaw_rad: float
    peak_relative_yaw_rad: float
    peak_force_n: float
    mean_force_n: float
    end_force_n: float
    transition_end_force_n: float
    peak_stroke_m: float
    peak_yaw_moment_nm: float
    steady_yaw_moment_nm: float
    dampers: list
    note: str
    history: dict = field(default_factory=dict, repr=False)

    def to_dict(self) -> dict:
        """The JSON entry (everything but the history).

        Returns
        -------
        dict
        """
        return {k: v for k, v in self.__dict__.items() if k != "history"}

    def report(self) -> str:
        """The card row's tail: peak / mean / end force [kN], peak stroke [mm].

        Returns
        -------
        str
        """
        return (f"  {self.peak_force_n / 1e3:.2f} / {self.mean_force_n / 1e3:.2f} / "
                f"{self.end_force_n / 1e3:.2f}, {self.peak_stroke_m * 1e3:.1f}")


def curve_transition(veh: Vehicle, damper: YawDamper, radius: float, length: float,
                     speed: float, rate: float = 1000.0, hold: float | None = None) -> dict:
    """Drive both bogies' yaw dampers through a transition into a curve (module docstring).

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
        Time in the full curve after the rear pivot left the transition [s]; default the
        larger of L / V and 2 s.

    Returns
    -------
    CurveTransition
        The dampers' forces, strokes and yaw moments through the transition and in the
        curve, with the leading damper's history.

    Raises
    ------
    VehicleError
        A radius, length or speed that is not positive.
    """
    from dampfit.models.simulation import simulate

    if radius <= 0 or length <= 0 or speed <= 0:
        raise VehicleError("--curve R,L,V: radius, transition length and speed must be positive")
    T = length / speed
    l2 = 2.0 * veh.lc
    hold = max(T, 2.0) if hold is None else hold
    t_end = (length + l2) / speed + hold
    t = np.arange(0.0, t_end + 0.5 / rate, 1.0 / rate)
    s1 = speed * t
    s2 = s1 - l2
    th1, Y1 = track_geometry(s1, radius, length)
    th2, Y2 = track_geometry(s2, radius, length)
    chord = (Y1 - Y2) / l2
    rel = [th1 - chord, th2 - chord]
    n = max(veh.n_dampers, 1)
    sides = [(1.0 if k % 2 == 0 else -1.0) for k in range(n)]
    forces, strokes = [], []
    for j in range(2):
        fj, xj = [], []
        for sd in sides:
            x = sd * veh.dy * rel[j]
            fj.append(simulate(damper.model, damper.values, t, x))
            xj.append(x)
        forces.append(fj)
        strokes.append(xj)
    moments = [-veh.dy * sum(sd * f for sd, f in zip(sides, forces[j])) for j in range(2)]
    on = t <= T + 1e-12
    absF = np.abs(np.array([f for fj in forces for f in fj]))
    lead = np.abs(np.array(forces[0]))
    end = float(absF[:, -1].max())
    i_t = min(int(np.searchsorted(t, T)), len(t) - 1)   # the leading bogie leaves the clothoid
    peak = float(absF.max())
    note = ("the dampers carry a static force in the steady curve "
            f"({end / 1e3:.3g} kN, {100 * end / max(peak, 1e-9):.0f} % of the peak): the card "
            "has a stiffness that does not relax (a parallel or oil-column stiffness), which "
            "resists the bogie's curving" if end > 0.05 * peak and end > 100.0 else
            "the dampers relax in the steady curve")
    return CurveTransition(
        radius_m=radius, transition_m=length, speed_ms=speed, transition_s=T,
        relative_yaw_rad=veh.lc / radius,
        peak_relative_yaw_rad=float(max(np.max(np.abs(r)) for r in rel)), peak_force_n=peak,
        mean_force_n=float(np.mean(lead[:, on])), end_force_n=end,
        transition_end_force_n=float(lead[:, i_t].max()),
        peak_stroke_m=float(max(np.max(np.abs(x)) for xj in strokes for x in xj)),
        peak_yaw_moment_nm=float(max(np.max(np.abs(m)) for m in moments)),
        steady_yaw_moment_nm=float(max(abs(m[-1]) for m in moments)),
        dampers=[{"bogie": j + 1, "side": "left" if sd > 0 else "right",
                  "peak_force_n": float(np.max(np.abs(f))), "end_force_n": float(f[-1])}
                 for j in range(2) for sd, f in zip(sides, forces[j])],
        note=note, history={"t_s": t, "stroke_m": strokes[0][0], "force_n": forces[0][0],
                            "yaw_moment_nm": moments[0]})
