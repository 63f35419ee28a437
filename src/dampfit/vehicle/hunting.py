r"""What a damper card means for the vehicle: linear lateral stability (hunting) and the yaw
damper's force through a curve transition.

**Model.**  A 4-axle vehicle on straight, rigid track: the carbody, two bogie frames and four
wheelsets, each in lateral displacement y and yaw psi (14 degrees of freedom; no roll).  Per
wheelset, linear Kalker creep with spin and the gravitational stiffness of the wheel loads
(V the speed, b the half distance of the rolling circles, r0 the rolling radius, lambda the
equivalent conicity, W the axle load; :func:`wheelset_terms`):

.. math::

    F_y = -2 f_{22} (\dot y / V - \psi) - 2 f_{23} (\dot\psi / V - \varepsilon_s y / r_0)
          - W \varepsilon_g y, \qquad
    M_z = -2 f_{11} b\,(b \dot\psi / V + \lambda y / r_0) + 2 f_{23} (\dot y / V - \psi)

(Garg & Dukkipati, Dynamics of Railway Vehicle Systems 1984; Wickens, Fundamentals of
Rail Vehicle Dynamics 2003), with f11 = G ab C11, f22 = G ab C22, f23 = G (ab)^1.5 C23
(times the vehicle's creep factor), a and b the semi-axes of the Hertz ellipse from the wheel
load (:func:`hertz_ellipse`; rolling radius and rail head radius), C_ij from Kalker's table at
that a/b and Poisson's ratio (:func:`kalker_coefficients`).  eps_g and eps_s are the
contact-angle parameters of equivalent circular-arc profiles (:meth:`Vehicle.contact_geometry`,
from the conicity and the wheel tread and rail head radii): eps_g = (delta_L - delta_R)/(2y) in
the track frame (gravitational stiffness W eps_g), eps_s = eps_g - phi/y relative to the
wheelset (spin), phi/y = delta0 / (b - delta0 r0) the roll of the arcs.  Primary suspension
per wheelset: 2 k_1y laterally between the wheelset and the frame at the axle's position
(+-a), 2 k_1x d_1^2 in yaw; secondary per bogie: 2 k_2y and 2 c_2y laterally between the frame
and the carbody at +-l (half the bogie-centre distance), 2 k_2x d_2^2 in yaw.

**The yaw dampers enter with their own dynamics from the card.**  Per bogie, ``n`` dampers
at a lateral half-spacing d_y, stroke s = d_y (psi_bogie - psi_body).  A card with a series
stiffness k_s (k_t, k_c averaged) is a Maxwell element: in yaw, the torque
T = k_r (dpsi - theta) = c_r theta' with k_r = n d_y^2 k_s, c_r = n d_y^2 c_eq and theta an
internal state per bogie; a card without one is a dashpot, T = c_r dpsi'.  c_eq is the
card's law (with its dry friction) linearised: its slope at rest, or its describing function
at the hunting amplitude,

.. math:: c_{eq}(v_a) = \frac{1}{\pi v_a}\int_0^{2\pi} F_{law}(v_a \sin\theta)\sin\theta\,d\theta,

v_a the dashpot's velocity amplitude when the least damped mode is scaled to the given wheelset
amplitude (iterated to a fixed point).  The speed found so is that at which a limit cycle of
that amplitude is neutrally stable by harmonic balance of the damper's law alone (contact and
suspension stay linear), not the linear critical speed; amplitudes beyond the flange
clearance (:func:`check_amplitude`) mean flange contact, which this model does not have.
**Free play** (the card's ``play``, half-width delta,
in series with k_s) is a dead zone: below it the damper carries no force, so at rest (small
amplitude) the vehicle runs as without yaw dampers; at an amplitude the spring-with-play enters
with its describing function, X the amplitude of the stroke across spring and play,

.. math:: k_{eq}(X) = k_s\left[1 - \frac{2}{\pi}\left(\arcsin\frac{\delta}{X}
          + \frac{\delta}{X}\sqrt{1 - \delta^2/X^2}\right)\right],\quad X > \delta,

and 0 for X <= delta (iterated with c_eq).  Valves are closed at hunting frequencies (the FSD
by-pass needs a half period longer than t_open; the position by-pass a stroke beyond x_h).

A stiffness at the piston node (the equivalent-parameter card's oil stiffness k_c, a gas
spring k_gas) sits where the kernel has it: across the dashpot, in series with k_s,
k_r (dpsi - theta) = c_r theta' + k_p,r theta with k_p,r = n d_y^2 k_par; on a rigid card it is
n d_y^2 k_par of yaw stiffness across the whole damper.  The gas preload is static and does
not enter.

**Stability.**  The eigenvalues of the first-order system against speed; every crossing of
zero by the least damped oscillatory mode's real part is bisected, so all the unstable speed
ranges are found (a carbody mode may hunt over a band and be stable again above it); the
critical speed is the first onset, with its frequency and its shape (kinetic-energy shares:
bogie hunting when the frames and wheelsets carry most of it, body hunting when the carbody
does); damping ratio zeta = -Re(lambda) / |lambda|.

**Curving**: :mod:`dampfit.vehicle.curving` (the dampers through a transition, from the
track's geometry) and :mod:`dampfit.vehicle.steady` (the whole vehicle's quasi-static
equilibrium in a curve).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from dampfit.vehicle.contact import Contact, VehicleError
from dampfit.vehicle.assembly import IPC, NQ, ipb, iyw, mck, system_matrix
from dampfit.vehicle.model import Vehicle, YawDamper, yaw_damper

from dampfit.models.params import ModelError

def _modes(A: np.ndarray):
    lam, vec = np.linalg.eig(A)
    osc = lam.imag > 1e-6
    return lam[osc], vec[:, osc]


def _least_damped(A: np.ndarray):
    lam, vec = _modes(A)
    i = int(np.argmax(lam.real))
    return lam[i], vec[:, i]


def mode_shares(veh: Vehicle, v: np.ndarray) -> dict:
    """Kinetic-energy shares of the carbody, the bogie frames and the wheelsets in a mode.

    Each coordinate's share is its mass (or inertia) times ``|v_i|^2`` over the sum.

    Parameters
    ----------
    veh : Vehicle
        The vehicle (its mass matrix).
    v : ndarray
        An eigenvector of :func:`system_matrix` (its first 14 entries, the coordinates, are used).

    Returns
    -------
    dict
        ``{"carbody": ..., "bogies": ..., "wheelsets": ...}``, fractions summing to 1.
    """
    q = v[:NQ]
    M = np.diag(mck(veh)[0])
    e = M * np.abs(q) ** 2
    tot = e.sum() or 1.0
    return {"carbody": float(e[:2].sum() / tot), "bogies": float(e[2:6].sum() / tot),
            "wheelsets": float(e[6:].sum() / tot)}


def _fixed_point(veh, V, damper, amplitude, creep, lam0):
    """(c_eq, k_eq, lambda, vector) of the mode that starts at the eigenvalue lam0, followed
    (nearest eigenvalue) while its own amplitude linearises the damper."""
    c = damper.c0
    k = damper.k_s
    target = lam0
    lam = v = prev = broyden = None
    scale_c, scale_k = max(abs(damper.c0), 1.0), max(damper.k_s or 1.0, 1.0)
    for _ in range(60):
        A = system_matrix(veh, V, damper, c, creep, k)
        lams, vecs = _modes(A)
        i = int(np.argmin(np.abs(lams - target)))
        lam, v = lams[i], vecs[:, i]
        target = lam
        yw = np.abs(v[[iyw(i) for i in range(4)]]).max()
        if yw == 0:
            break
        scale = amplitude / yw
        dpsi = v[[ipb(0), ipb(1)]] - v[IPC]
        if damper.k_s is not None:
            th = v[2 * NQ:2 * NQ + 2]
            va = abs(lam) * veh.dy * np.abs(th).max() * scale
            k_new = damper.k_eq(veh.dy * np.abs(dpsi - th).max() * scale)
        else:
            va = abs(lam) * veh.dy * np.abs(dpsi).max() * scale
            k_new = k
        c_new = damper.c_eq(va)
        if abs(c_new - c) <= 1e-6 * abs(c) and (k is None or abs(k_new - k) <= 1e-6 * (
                damper.k_s or 1.0)):
            c, k = c_new, k_new
            A = system_matrix(veh, V, damper, c, creep, k)
            lams, vecs = _modes(A)
            i = int(np.argmin(np.abs(lams - target)))
            lam, v = lams[i], vecs[:, i]
            break
        h = c_new - c                   # the residual of c = c_eq(c)
        if damper.play <= 0.0 and prev is not None and h != prev[1]:
            # secant on the residual (no play: c is the only unknown)
            c_next = c - h * (c - prev[0]) / (h - prev[1])
            prev = (c, h)
            c = c_next if c_next > 0 else 0.5 * (c + c_new)
        elif damper.play > 0.0 and k is not None:
            # free play: c and k together, by Broyden's method on the residual in units of
            # c0 and k_s; its first step is the halving step, and a step that would make
            # either negative is halved instead
            x = np.array([c / scale_c, k / scale_k])
            g = np.array([h / scale_c, (k_new - k) / scale_k])
            if broyden is None:
                J = -2.0 * np.eye(2)
            else:
                dx, dg = x - broyden[0], g - broyden[1]
                J = broyden[2]
                if dx @ dx > 0:
                    J = J + np.outer(dg - J @ dx, dx) / (dx @ dx)
            try:
                step = -np.linalg.solve(J, g)
            except np.linalg.LinAlgError:
                step = 0.5 * g
            x_new = x + step
            if not np.all(np.isfinite(x_new)) or x_new[0] <= 0 or x_new[1] < 0:
                x_new, J = x + 0.5 * g, -2.0 * np.eye(2)
            broyden = (x, g, J)
            c, k = float(x_new[0] * scale_c), float(x_new[1] * scale_k)
            continue
        else:
            prev = (c, h)
            c = 0.5 * (c + c_new)
        k = None if k is None else 0.5 * (k + k_new)
    return c, k, lam, v


def _amplitude_modes(veh, V, damper, amplitude, creep, n_modes: int = 3):
    """(c_eq, k_eq, lambda, vector) at the hunting amplitude: each of the ``n_modes`` least
    damped modes at rest is scaled to the wheelset amplitude, the dashpot's velocity
    amplitude (and the stroke across the spring and its play) taken from it and the damper
    linearised there, iterated to a fixed point for that mode; the least stable of these
    limit-cycle candidates is returned (a carbody mode with a small wheelset motion can be
    the least damped at rest while a bogie mode, whose amplitude softens the damper, is the
    one that hunts)."""
    k0 = 0.0 if (damper.play > 0.0 and damper.k_s is not None) else None
    lams = _modes(system_matrix(veh, V, damper, None, creep, k0))[0]
    best = None
    for lam0 in lams[np.argsort(-lams.real)][:n_modes]:
        out = _fixed_point(veh, V, damper, amplitude, creep, lam0)
        if out[2] is not None and (best is None or out[2].real > best[2].real):
            best = out
    return best


def _amplitude_ceq(veh, V, damper, amplitude, creep):
    """(c_eq, k_eq) of the least stable limit-cycle candidate (:func:`_amplitude_modes`)."""
    return _amplitude_modes(veh, V, damper, amplitude, creep)[:2]


def check_amplitude(veh: Vehicle, amplitude: float | None) -> None:
    """Refuse a wheelset amplitude the linear contact cannot stand for.

    Beyond the flange clearance the flange is in contact, which the linear wheel-rail model
    does not have.

    Parameters
    ----------
    veh : Vehicle
        The vehicle (its ``flange_clearance`` [m]).
    amplitude : float or None
        The wheelset's lateral amplitude [m]; ``None``: nothing to check.

    Raises
    ------
    VehicleError
        The vehicle gives no flange clearance, or the amplitude is not in (0, clearance].
    """
    if amplitude is None:
        return
    if veh.flange_clearance is None:
        raise VehicleError(f"amplitude: the vehicle {veh.name} gives no [wheelset] "
                           "flange_clearance_m, which bounds the amplitudes a linear contact "
                           "can stand for")
    if not 0 < amplitude <= veh.flange_clearance:
        raise VehicleError(f"amplitude {amplitude * 1e3:g} mm: expected a wheelset amplitude "
                           f"above 0 and within the flange clearance of {veh.name} "
                           f"({veh.flange_clearance * 1e3:g} mm either side, [wheelset] "
                           "flange_clearance_m); beyond it the flange is in contact and the "
                           "linear wheel-rail model does not hold")


def max_real(veh: Vehicle, V: float, damper: YawDamper | None, amplitude: float | None = None,
             creep=None) -> tuple[float, complex, np.ndarray, float | None]:
    """The least damped oscillatory mode of the vehicle at speed V.

    Without an amplitude the damper is linearised at rest (its slope ``c0``; a damper with free
    play carries nothing, so the vehicle's own mode); with one, the damper is linearised at the
    limit cycle of that wheelset amplitude (describing functions c_eq and k_eq iterated to a
    fixed point for each of the three least damped modes, the least stable kept).

    Parameters
    ----------
    veh : Vehicle
        The vehicle.
    V : float
        Speed [m/s].
    damper : YawDamper or None
        The yaw damper; ``None``: none fitted.
    amplitude : float, optional
        Wheelset lateral amplitude [m] for the harmonic linearisation.
    creep : Contact or tuple, optional
        The contact (see :func:`system_matrix`).

    Returns
    -------
    tuple
        ``(Re lambda [1/s], lambda [1/s], eigenvector, c_eq [N s/m] or None)``; c_eq is
        ``None`` when the damper was linearised at rest.
    """
    c, k = None, None
    if damper is not None and amplitude:
        c, k, lam, v = _amplitude_modes(veh, V, damper, amplitude, creep)
        return float(lam.real), lam, v, c
    if damper is not None and damper.play > 0.0:
        k = 0.0
    A = system_matrix(veh, V, damper, c, creep, k)
    lam, v = _least_damped(A)
    return float(lam.real), lam, v, c


@dataclass
class Stability:
    """The result of a stability sweep (:func:`stability`).

    Parameters
    ----------
    critical_speed : float or None
        The first onset of instability [m/s]; ``None``: stable over the whole sweep.
    frequency : float or None
        Frequency of the unstable mode at the critical speed [Hz].
    mode : str or None
        ``"bogie hunting"`` or ``"body hunting"`` (carbody share of the kinetic energy above 0.5).
    shares : dict
        Kinetic-energy shares of that mode (:func:`mode_shares`).
    zeta : list
        ``[V, zeta]`` per sweep speed [m/s, -], zeta = -Re(lambda) / |lambda| of the least damped
        mode.
    roots : list
        ``[V, Re lambda, Im lambda]`` per sweep speed [m/s, 1/s, rad/s] of that mode.
    c_eq : float or None
        The damper's linearised damping at the critical speed [N s/m].
    k_eq : float or None
        Its series stiffness as linearised (free play) [N/m].
    ranges : list of dict
        Every unstable speed range: ``from_ms``, ``to_ms`` (``None``: still unstable at the
        sweep's end), ``from_sweep_start``, ``mode``, ``frequency_hz``, ``shares``.
    """
    critical_speed: float | None       # m/s (None: stable over the whole sweep)
    frequency: float | None             # Hz at the critical speed
    mode: str | None
    shares: dict
    zeta: list                          # [[V, zeta_min], ...]
    roots: list                         # [[V, re, im], ...] of the least damped mode
    c_eq: float | None                  # the damper's c_eq at the critical speed
    k_eq: float | None = None           # its series stiffness as linearised (free play)
    ranges: list = field(default_factory=list)   # every unstable speed range (see stability)


def stability(veh: Vehicle, damper: YawDamper | None, speeds: np.ndarray,
              amplitude: float | None = None, contact: Contact | None = None) -> Stability:
    """Sweep the speeds and find every unstable speed range of the vehicle.

    At each speed the least damped mode is found (:func:`max_real`); every sign change of its
    real part between two sweep speeds is bisected to 1e-4 m/s, so a mode that is unstable over
    a band and stable again above it is found too.  The critical speed is the first onset.

    Parameters
    ----------
    veh : Vehicle
        The vehicle.
    damper : YawDamper or None
        The yaw damper; ``None``: none fitted.
    speeds : ndarray
        Sweep speeds [m/s], increasing.
    amplitude : float, optional
        Wheelset amplitude [m] at which the damper is linearised (default: at rest).
    contact : Contact, optional
        The contact; default :meth:`Vehicle.contact`.

    Returns
    -------
    Stability
        Critical speed, its frequency, mode and shares, the damping ratio and root locus over the
        sweep, c_eq and k_eq at the critical speed, and the unstable ranges.
    """
    creep = contact or veh.contact()
    zeta, roots, res = [], [], []
    for V in speeds:
        re, lam, v, c = max_real(veh, float(V), damper, amplitude, creep)
        zeta.append([float(V), float(-lam.real / abs(lam))])
        roots.append([float(V), float(lam.real), float(lam.imag)])
        res.append(re)

    def bisect(lo, hi, rising):
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            unstable = max_real(veh, mid, damper, amplitude, creep)[0] >= 0
            if unstable == rising:
                hi = mid
            else:
                lo = mid
            if hi - lo < 1e-4:
                break
        return 0.5 * (lo + hi)

    ranges = []
    start = float(speeds[0]) if res and res[0] >= 0 else None
    for i in range(1, len(res)):
        lo, hi = float(speeds[i - 1]), float(speeds[i])
        if res[i - 1] < 0 <= res[i]:
            start = bisect(lo, hi, True)
        elif res[i - 1] >= 0 > res[i] and start is not None:
            ranges.append([start, bisect(lo, hi, False)])
            start = None
    if start is not None:
        ranges.append([start, None])
    if not ranges:
        return Stability(None, None, None, {}, zeta, roots, None)
    out = []
    for lo, hi in ranges:
        re, lam, v, c = max_real(veh, lo, damper, amplitude, creep)
        sh = mode_shares(veh, v)
        out.append({"from_ms": lo, "to_ms": hi,
                    "from_sweep_start": lo == float(speeds[0]) and res[0] >= 0,
                    "mode": "body hunting" if sh["carbody"] > 0.5 else "bogie hunting",
                    "frequency_hz": float(lam.imag / (2 * np.pi)), "shares": sh})
    crit = out[0]["from_ms"]
    re, lam, v, c = max_real(veh, crit, damper, amplitude, creep)
    k = None
    if damper is not None and damper.play > 0.0:
        k = _amplitude_ceq(veh, crit, damper, amplitude, creep)[1] if amplitude else 0.0
    return Stability(crit, out[0]["frequency_hz"], out[0]["mode"], out[0]["shares"], zeta,
                     roots, c if c is not None else (damper.c0 if damper else None), k, out)


def with_values(damper: YawDamper, values: dict) -> YawDamper:
    """The yaw damper rebuilt from its model with some parameter values changed.

    Parameters
    ----------
    damper : YawDamper
        The damper.
    values : dict
        Parameter name -> new value [SI]; the others are kept.

    Returns
    -------
    YawDamper
        The new damper (see :func:`~dampfit.vehicle.model.yaw_damper`).

    Raises
    ------
    ModelError
        The model refuses the values.
    """
    return yaw_damper(damper.model, {**damper.values, **values}, damper.name)


def sensitivity(veh: Vehicle, damper: YawDamper, vc: float, params: list[str],
                amplitude: float | None = None, rel: float = 0.02,
                contact: Contact | None = None) -> dict:
    """Relative sensitivity (p / Vc) dVc/dp of the critical speed to the card's parameters.

    Central differences: each parameter times 1 +- ``rel``, the critical speed found each time
    by :func:`stability` over 21 speeds from 0.6 Vc to 1.6 Vc.  A parameter is left out when it
    is zero or absent, when the model refuses a changed value, or when either search finds the
    vehicle stable.

    Parameters
    ----------
    veh : Vehicle
        The vehicle.
    damper : YawDamper
        The card's damper.
    vc : float
        The critical speed with the card as it is [m/s].
    params : list of str
        The parameter names.
    amplitude : float, optional
        Wheelset amplitude [m] of the linearisation.
    rel : float
        Relative step [-].
    contact : Contact, optional
        The contact; default the vehicle's.

    Returns
    -------
    dict
        Parameter name -> (p / Vc) dVc/dp [-].
    """
    out = {}
    speeds = np.linspace(0.6 * vc, 1.6 * vc, 21)
    for name in params:
        p0 = damper.values.get(name)
        if not p0:
            continue
        vs = []
        for s in (1 + rel, 1 - rel):
            try:
                d2 = with_values(damper, {name: p0 * s})
            except ModelError:
                vs = []
                break
            vs.append(stability(veh, d2, speeds, amplitude, contact).critical_speed)
        if len(vs) == 2 and None not in vs:
            out[name] = float((vs[0] - vs[1]) / (2 * rel * vc))
    return out


# the vehicle-side assumptions of the sensitivity table: (name, what, unit, range)
# range: (low, high) values, or ("x", f_lo, f_hi) factors of the value in use
VEHICLE_ASSUMPTIONS = (
    ("creep_factor", "creep factor on Kalker's coefficients", "-", (0.6, 1.0)),
    ("conicity", "equivalent conicity", "-", (0.10, 0.25)),
    ("wheel_profile_radius", "equivalent tread radius (gravitational stiffness, spin; "
     "'none': coned wheels on knife-edge rails)", "m", (None, 0.34)),
    ("dy", "yaw damper half-spacing d_y", "m", ("x", 0.9, 1.1)),
    ("k_s", "yaw damper series stiffness (seed 003's k_2x)", "N/m", ("x", 0.5, 2.0)),
    ("k2x", "secondary longitudinal stiffness per side", "N/m", ("x", 0.5, 2.0)),
)


def _with_assumption(veh: Vehicle, damper: YawDamper | None, name: str, value):
    if name == "k_s":
        return veh, replace(damper, k_s=value)
    return replace(veh, **{name: value}), damper


def vehicle_sensitivity(veh: Vehicle, damper: YawDamper | None, vc: float,
                        amplitude: float | None = None, rel: float = 0.05) -> list[dict]:
    """The critical speed against the vehicle-side assumptions (not the card's).

    For each of :data:`VEHICLE_ASSUMPTIONS`: the relative sensitivity (p / Vc) dVc/dp by central
    differences of +-``rel`` (10 speeds from 0.8 Vc to 1.25 Vc), and the critical speed at the two
    ends of a plausible range (28 speeds from 0.3 Vc to 3 Vc).  The damper rows are left out
    without a damper (k_s also without a series stiffness); the tread radius and the creep factor
    are listed as not used when the profiles or given f11, f22 replace them.

    Parameters
    ----------
    veh : Vehicle
        The vehicle.
    damper : YawDamper or None
        The yaw damper.
    vc : float
        The critical speed as the vehicle is [m/s].
    amplitude : float, optional
        Wheelset amplitude [m] of the linearisation.
    rel : float
        Relative step [-].

    Returns
    -------
    list of dict
        ``name``, ``what``, ``unit``, ``value`` (in use), ``sensitivity`` [-] (``None`` when a
        search finds the vehicle stable), ``range`` (the two ends) and ``critical_speed_ms`` at
        them (``None``: stable up to 3 Vc).
    """
    near = np.linspace(0.8 * vc, 1.25 * vc, 10)
    wide = np.linspace(0.3 * vc, 3.0 * vc, 28)
    out = []
    for name, what, unit, rng in VEHICLE_ASSUMPTIONS:
        if name in ("dy", "k_s") and (damper is None or (name == "k_s" and damper.k_s is None)):
            continue
        p0 = damper.k_s if name == "k_s" else getattr(veh, name)
        p0 = None if p0 is None else float(p0)
        row = {"name": name, "what": what, "unit": unit, "value": p0,
               "sensitivity": None, "range": None, "critical_speed_ms": None}
        if name == "wheel_profile_radius" and veh.profile_geometry:
            row["what"] += " (not used: the contact angles are the profiles')"
            row["value"] = None
            out.append(row)
            continue
        if name == "creep_factor" and veh.f11 and veh.f22:
            row["what"] += " (not used: the vehicle gives f11, f22)"
            out.append(row)
            continue
        if p0:
            vs = []
            for fac in (1 + rel, 1 - rel):
                v2, d2 = _with_assumption(veh, damper, name, p0 * fac)
                vs.append(stability(v2, d2, near, amplitude).critical_speed)
            if None not in vs:
                row["sensitivity"] = float((vs[0] - vs[1]) / (2 * rel * vc))
        ends = [p0 * rng[1], p0 * rng[2]] if rng[0] == "x" and p0 else list(rng)
        if rng[0] == "x" and not p0:
            continue
        row["range"] = ends
        row["critical_speed_ms"] = [
            stability(*_with_assumption(veh, damper, name, e), wide, amplitude).critical_speed
            for e in ends]
        out.append(row)
    return out


def speed_band(vc: float, sens: dict, damper: YawDamper, stderr: dict,
               correlation: dict | None = None) -> list[float] | None:
    """Critical-speed band of +-1 sigma over the card's standard errors.

    Linear propagation: with g_i = dVc/dp_i = S_i Vc / p_i (S the relative sensitivities) and
    s_i the standard errors, sigma^2 = g^T (R o s s^T) g, R the card's correlation matrix
    (identity without one).

    Parameters
    ----------
    vc : float
        The critical speed [m/s].
    sens : dict
        Relative sensitivities (p / Vc) dVc/dp by parameter (:func:`sensitivity`).
    damper : YawDamper
        The damper (its parameter values p).
    stderr : dict
        Standard error of each parameter [SI].
    correlation : dict, optional
        Correlation coefficients keyed ``"a,b"`` (either order).

    Returns
    -------
    list of float or None
        ``[Vc - sigma, Vc + sigma]`` [m/s]; ``None`` when no parameter has both a sensitivity
        and a standard error.
    """
    names = [n for n in sens if stderr.get(n)]
    if not names:
        return None
    g = np.array([sens[n] * vc / damper.values[n] for n in names])
    s = np.array([float(stderr[n]) for n in names])
    R = np.eye(len(names))
    for i, a in enumerate(names):
        for j, b in enumerate(names):
            if i != j and correlation:
                R[i, j] = correlation.get(f"{a},{b}", correlation.get(f"{b},{a}", 0.0))
    var = float(g @ (R * np.outer(s, s)) @ g)
    sd = math.sqrt(max(var, 0.0))
    return [vc - sd, vc + sd]



def override(veh: Vehicle, conicity: float | None = None) -> Vehicle:
    """The vehicle with its equivalent conicity replaced (``--conicity``).

    Parameters
    ----------
    veh : Vehicle
        The vehicle.
    conicity : float, optional
        The equivalent conicity lambda [-]; ``None``: the vehicle unchanged.

    Returns
    -------
    Vehicle
        The vehicle, a copy when changed.
    """
    return veh if conicity is None else replace(veh, conicity=conicity)


def klingel_wavelength(veh: Vehicle) -> float:
    """Klingel's kinematic wavelength of a coned wheelset, 2 pi sqrt(b r0 / lambda).

    Parameters
    ----------
    veh : Vehicle
        The vehicle (b, r0 [m] and the conicity lambda [-]).

    Returns
    -------
    float
        The wavelength [m].
    """
    return 2 * math.pi * math.sqrt(veh.b * veh.r0 / veh.conicity)

