r"""Ride comfort of the linear vehicle on random track: the floor's lateral acceleration over
the bogies and at mid-car, Sperling's Wz and EN 12299's weighted rms, from the ERRI B176
spectra of the track's alignment and cross-level.

**Model.**  The 14-DOF lateral model of :mod:`dampfit.vehicle.hunting` (its
:func:`~dampfit.vehicle.assembly.system_matrix`, with the yaw damper from the card linearised
at rest, its Maxwell states included) plus the carbody's roll phi_c and the bogie frames'
roll phi_b,j, 17 coordinates; without the frames' roll data (:func:`frames_roll`) they roll
with the track (phi_b,j the mean cross-level angle of their two wheelsets, the primary rigid
in roll), 15 coordinates.  Added to the matrices, with h_cs = h_c - h_s the height of the
carbody's cg above the secondary lateral spring and damper:

- the secondary lateral elements act at the carbody point that moves by
  y_c + x psi_c + h_cs phi_c (a point a height h below the cg moves +h phi laterally), and at
  the frame point y_b - (h_s - h_b) phi_b;
- per bogie, the roll stiffness 2 k_2z d_2z^2 + k_arb and damping 2 c_2z d_2z^2 between the
  carbody and the frame (air springs per side at +-d_2z, anti-roll bar);
- the body's weight on its rolled supports, -m_c g h_cs in roll (destabilising);
- the primary lateral elements act at the frame point y_b + (h_b - r0) phi_b;
- with the frames' roll: per wheelset the primary roll stiffness and damping 2 k_1z d_1^2,
  2 c_1z d_1^2 between phi_b,j and the wheelset's cross-level phi_t,i, and the weight on the
  rolled frame, -g [m_c/2 (h_s - h_b) + (m_b + m_c/2)(h_b - r0)] (the body's share on the
  air-spring seats above the frame's cg, everything on the primary springs below it).

With h_cs = 0 and the frames on the track the carbody's roll is uncoupled and the other 14
coordinates are exactly hunting's system (tests/vehicle/test_ride.py checks its eigenvalues).

**Excitation** (absolute coordinates, x forward, y left, z up): the track centre line's
lateral alignment y_a(s) and the cross-level angle phi_t(s) (left rail high positive) reach
wheelset i at x_i (from the carbody centre) with the delay tau_i = (x_1 - x_i)/V behind the
leading wheelset, U_i(omega) = exp(-i omega tau_i) U(omega).  The alignment enters where the
wheelset's position relative to the rails does, the rolling-radius difference, the contact
angles' gravitational stiffness and the spin (:func:`~dampfit.vehicle.assembly.wheelset_terms`'
y column with y_w - y_a; the lateral creepage y_w'/V - psi_w in absolute coordinates does not
see it); the cross-level tilts the normal forces, -W phi_t on each wheelset (W the axle load),
and rolls the bogie frames.  The two irregularities are taken independent.

**ERRI B176 spectra** (ORE B176 / ERRI B176 RP1, 1989; the "low" and "high" levels used for
European and Chinese high-speed vehicles), Omega [rad/m] the spatial frequency, one-sided:

.. math::

    S_a(\Omega) = \frac{A_a \Omega_c^2}{(\Omega^2 + \Omega_r^2)(\Omega^2 + \Omega_c^2)},\qquad
    S_c(\Omega) = \frac{A_v \Omega_c^2 \Omega^2 / b^2}
                       {(\Omega^2 + \Omega_r^2)(\Omega^2 + \Omega_c^2)(\Omega^2 + \Omega_s^2)}

[m^2/(rad/m) and rad^2/(rad/m)], Omega_c = 0.8246, Omega_r = 0.0206, Omega_s = 0.438 rad/m,
A_a = 2.119e-7 (low) or 6.125e-7 (high), A_v = 4.032e-7 or 10.80e-7 [m rad], b = 0.75 m half
the rail spacing (S_c is the angle's spectrum).  The constants as found in public track
codes (``search``/``find_string`` for 2.119e-7 and 0.8246: a MATLAB "German track spectrum"
function and a Python ERRI plot script give the same numbers).  In time frequency f [Hz] at
speed V: S(f) = S(Omega = 2 pi f / V) 2 pi / V.

**Responses.**  The lateral acceleration an accelerometer on the floor measures at x (over the
front bogie x = l, mid-car 0, over the rear bogie -l), h_f = h_c - h_floor below the cg:

.. math:: a_y = \ddot y_c + x \ddot\psi_c + h_f \ddot\phi_c + g \phi_c

(the gravity term: the instrument rolls with the body).  Its spectrum
S_y(f) = |H_a|^2 S_a(f) + |H_c|^2 S_c(f), H from the first-order system x' = A x + B u
+ B_1 u' solved at each frequency of the grid (:func:`frequency_grid`: 400 logarithmic points
over 0.1-30 Hz plus 41 points over +-6 half-bandwidths of every mode with a damping ratio
below 0.3 in that band; refining it twice moves Wz by less than 0.5 %, tested).

**Sperling's Wz** (lateral), in the spectral form:

.. math::

    W_z = \left[2\cdot 10^4 \int S_y(f) B_s^2(f)\,df\right]^{0.15},\quad
    B_s(f) = 0.737\sqrt{\frac{1.911 f^2 + (0.25 f^2)^2}
                         {(1 - 0.277 f^2)^2 + (1.563 f - 0.0368 f^3)^2}}

(Sperling's weighting for lateral comfort, 1.25 times the vertical 0.588 curve; Garg &
Dukkipati, Dynamics of Railway Vehicle Systems 1984, sec. 12; the same form in the public
MATLAB ``sperling.m`` found by ``search``).  For a sinusoid of amplitude a [m/s^2] at f it is
Sperling's single-frequency index (100 a B_s(f))^0.3 (a in cm/s^2 in his formula), the
2 e4 turning the one-sided PSD into the squared amplitude in (cm/s^2)^2.

**EN 12299's N_MV** (simplified method) = 6 sqrt(a_XP95^2 + a_YP95^2 + a_ZP95^2) per floor
position, a_P95 the 95th percentile of the 5 s rms of the W_d (x, y) or W_b (z) weighted
acceleration.  For a stationary Gaussian response of spectrum G = |W|^2 S the 5 s mean square
has mean sigma^2 = int G df and variance int G^2 df / T (T = 5 s): the 95th percentile is taken
as sigma^2 + 1.645 sqrt(int G^2 df / T), a_P95 its square root (:func:`p95_weighted`, checked
against a Gaussian record).  y from the lateral model above; z and x from
:func:`vertical_system` (the rigid carbody and frames in bounce and pitch on the ERRI vertical
profile; x the pitch's share only, no surge), when the vehicle gives its vertical data, else
``n_mv`` is null and the note names the keys.  W_d: ISO 2631-1 / EN 12299 (band limits 0.4
and 100 Hz, 2nd-order Butterworth; a-v transition f3 = f4 = 2 Hz, Q4 = 0.63); W_b
(:func:`wb_weight`); the same constants as the public comfpy's ``filters.Wd``/``Wb``.

**Above the critical speed** the linear response grows without bound: no number is given.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from dampfit.vehicle.contact import G_ACC, VehicleError
from dampfit.vehicle.assembly import (NQ, ipw, iyw, mck, suspension_terms, system_matrix,
                                      wheelset_terms)
from dampfit.vehicle.model import Vehicle, YawDamper

IRC = NQ          # the carbody's roll, the 15th coordinate
NR = NQ + 1

# ERRI B176 (ORE B176) constants
OMEGA_C = 0.8246   # rad/m
OMEGA_R = 0.0206   # rad/m
OMEGA_S = 0.438    # rad/m
B_TRACK = 0.75     # m, half the rail spacing
LEVELS = {"low": (2.119e-7, 4.032e-7), "high": (6.125e-7, 10.80e-7)}   # (A_a, A_v) [m rad]
F_LO, F_HI = 0.1, 30.0   # Hz, the response grid
P95_WINDOW = 5.0         # s, EN 12299's rms window
_ROLL_KEYS = (("I_cx", "[carbody] roll_inertia_kgm2"), ("h_floor", "[carbody] floor_height_m"),
              ("k2z", "[secondary] vertical_stiffness_n_per_m"),
              ("d2z", "[secondary] vertical_half_spacing_m"),
              ("h_s", "[secondary] lateral_height_m"))


def check_roll(veh: Vehicle) -> None:
    """Refuse a vehicle without the carbody-roll data the ride model needs.

    Parameters
    ----------
    veh : Vehicle
        The vehicle.

    Raises
    ------
    VehicleError
        Naming the missing keys.
    """
    missing = [key for name, key in _ROLL_KEYS if getattr(veh, name) is None]
    if missing:
        raise VehicleError(f"vehicle {veh.name}: the ride model needs {', '.join(missing)} "
                           "(the carbody's roll; see the coach-003 preset)")


def erri_psd(omega: np.ndarray, level: str = "low") -> tuple[np.ndarray, np.ndarray]:
    """ERRI B176 one-sided spectra of alignment and cross-level angle (module docstring).

    Parameters
    ----------
    omega : ndarray
        Spatial frequency Omega [rad/m].
    level : str
        ``"low"`` or ``"high"``.

    Returns
    -------
    S_a : ndarray
        Alignment [m^2/(rad/m)].
    S_c : ndarray
        Cross-level angle [rad^2/(rad/m)].
    """
    (A_a, A_v), w2, base = _erri_base(omega, level)
    return A_a * base, A_v * base * w2 / (B_TRACK ** 2 * (w2 + OMEGA_S ** 2))


def _erri_base(omega, level: str):
    """The level's (A_a, A_v), Omega^2 and the shape Omega_c^2 / ((Omega^2 + Omega_r^2)
    (Omega^2 + Omega_c^2)) that the ERRI B176 spectra share."""
    if level not in LEVELS:
        raise VehicleError(f"ride level {level!r}: expected one of {', '.join(LEVELS)}")
    w2 = np.asarray(omega, dtype=float) ** 2
    return LEVELS[level], w2, OMEGA_C ** 2 / ((w2 + OMEGA_R ** 2) * (w2 + OMEGA_C ** 2))


def erri_vertical_psd(omega: np.ndarray, level: str = "low") -> np.ndarray:
    """ERRI B176 one-sided spectrum of the vertical profile (the mean of the two rails),
    A_v Omega_c^2 / ((Omega^2 + Omega_r^2)(Omega^2 + Omega_c^2)) [m^2/(rad/m)].

    Parameters
    ----------
    omega : ndarray
        Spatial frequency Omega [rad/m].
    level : str
        ``"low"`` or ``"high"``.

    Returns
    -------
    ndarray
        S_v [m^2/(rad/m)].
    """
    (_A_a, A_v), _w2, base = _erri_base(omega, level)
    return A_v * base


def track_psd_hz(f: np.ndarray, V: float, level: str = "low") -> tuple[np.ndarray, np.ndarray]:
    """The ERRI spectra in time frequency at speed V: S(f) = S(2 pi f / V) 2 pi / V.

    Parameters
    ----------
    f : ndarray
        Frequency [Hz].
    V : float
        Speed [m/s].
    level : str
        ``"low"`` or ``"high"``.

    Returns
    -------
    tuple of ndarray
        Alignment [m^2/Hz] and cross-level angle [rad^2/Hz].
    """
    Sa, Sc = erri_psd(2 * np.pi * np.asarray(f) / V, level)
    return Sa * 2 * np.pi / V, Sc * 2 * np.pi / V


def sperling_weight(f: np.ndarray, direction: str = "lateral") -> np.ndarray:
    """Sperling's frequency weighting B(f): lateral B_s (module docstring), or vertical
    B_w = B_s / 1.25 (the 0.588 curve).

    Parameters
    ----------
    f : ndarray
        Frequency [Hz].
    direction : str
        ``"lateral"`` or ``"vertical"``.

    Returns
    -------
    ndarray
        B [-].
    """
    f = np.asarray(f, dtype=float)
    num = 1.911 * f ** 2 + (0.25 * f ** 2) ** 2
    den = (1 - 0.277 * f ** 2) ** 2 + (1.563 * f - 0.0368 * f ** 3) ** 2
    return (0.737 if direction == "lateral" else 0.588) * np.sqrt(num / den)


def sperling_wz(f: np.ndarray, S: np.ndarray, direction: str = "lateral") -> float:
    """Sperling's Wz of a one-sided acceleration spectrum (module docstring).

    Parameters
    ----------
    f : ndarray
        Frequencies [Hz], increasing.
    S : ndarray
        One-sided PSD of the acceleration [(m/s^2)^2/Hz].
    direction : str
        ``"lateral"`` or ``"vertical"`` (the weighting).

    Returns
    -------
    float
        Wz [-].
    """
    return float((2e4 * np.trapezoid(S * sperling_weight(f, direction) ** 2, f)) ** 0.15)


def wd_weight(f: np.ndarray) -> np.ndarray:
    """|W_d(f)| of ISO 2631-1 / EN 12299 (horizontal, seated and standing).

    Parameters
    ----------
    f : ndarray
        Frequency [Hz].

    Returns
    -------
    ndarray
        |W_d| [-].
    """
    s = 2j * np.pi * np.asarray(f, dtype=float)
    w1, w2, w3, w4, q4 = (2 * np.pi * 0.4, 2 * np.pi * 100.0, 2 * np.pi * 2.0, 2 * np.pi * 2.0,
                          0.63)
    r2 = math.sqrt(2.0)
    hh = 1.0 / (1 + r2 * w1 / s + (w1 / s) ** 2)
    hl = 1.0 / (1 + r2 * s / w2 + (s / w2) ** 2)
    ht = (1 + s / w3) / (1 + s / (q4 * w4) + (s / w4) ** 2)
    return np.abs(hh * hl * ht)


def wb_weight(f: np.ndarray) -> np.ndarray:
    """|W_b(f)| of EN 12299 (vertical, railway): band limits 0.4 and 100 Hz (2nd-order
    Butterworth), a-v transition f3 = f4 = 16 Hz, Q4 = 0.63, upward step f5 = 2.5 Hz, Q5 = 0.8,
    f6 = 4 Hz, Q6 = 0.8, gain K = 0.4 (so 0.4 below 2 Hz and 1.024 x the transition above
    4 Hz; the same constants in the public comfpy ``filters.Wb``).

    Parameters
    ----------
    f : ndarray
        Frequency [Hz].

    Returns
    -------
    ndarray
        |W_b| [-].
    """
    s = 2j * np.pi * np.asarray(f, dtype=float)
    w1, w2, w3, w4, q4 = (2 * np.pi * 0.4, 2 * np.pi * 100.0, 2 * np.pi * 16.0,
                          2 * np.pi * 16.0, 0.63)
    w5, q5, w6, q6, K = 2 * np.pi * 2.5, 0.8, 2 * np.pi * 4.0, 0.8, 0.4
    r2 = math.sqrt(2.0)
    hh = 1.0 / (1 + r2 * w1 / s + (w1 / s) ** 2)
    hl = 1.0 / (1 + r2 * s / w2 + (s / w2) ** 2)
    ht = (1 + s / w3) / (1 + s / (q4 * w4) + (s / w4) ** 2)
    hs = K * (1 + s / (q5 * w5) + (s / w5) ** 2) / (1 + s / (q6 * w6) + (s / w6) ** 2)
    return np.abs(hh * hl * ht * hs)


def p95_weighted(f: np.ndarray, S: np.ndarray, T: float = P95_WINDOW, weight=None) -> float:
    """The 95th percentile of the T-second rms of the weighted signal (Gaussian, stationary).

    Parameters
    ----------
    f : ndarray
        Frequencies [Hz].
    S : ndarray
        One-sided PSD [(m/s^2)^2/Hz].
    T : float
        The rms window [s].
    weight : callable, optional
        |W(f)|; default :func:`wd_weight`.

    Returns
    -------
    float
        a_P95 [m/s^2].
    """
    G = (weight or wd_weight)(f) ** 2 * S
    ms = np.trapezoid(G, f)
    sd = math.sqrt(np.trapezoid(G * G, f) / T)
    return math.sqrt(ms + 1.645 * sd)


# ---------------------------------------------------------------------------------------------
# the model
# ---------------------------------------------------------------------------------------------
@dataclass
class RideSystem:
    """The ride model at one speed as a state-space system (:func:`ride_system`).

    x' = A x + B w, accelerations y = C x + D w, with w = [u, u'], u = [y_a at the four
    wheelsets, phi_t at the four wheelsets] (8 channels, so w has 16).

    Parameters
    ----------
    A : ndarray
        (n, n), n = 30 or 32 (Maxwell yaw-damper states).
    B : ndarray
        (n, 16).
    C : ndarray
        (3, n): the floor's lateral acceleration over the front bogie, mid-car, over the rear
        bogie [m/s^2].
    D : ndarray
        (3, 16).
    delays : ndarray
        tau_i [s] of the four wheelsets behind the leading one.
    positions : list
        (name, x [m]) of the three outputs.
    """
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    delays: np.ndarray
    positions: list

    def stable(self) -> bool:
        """Whether every eigenvalue has a negative real part."""
        return bool(np.linalg.eigvals(self.A).real.max() < 0)


def _wheelset_x(veh: Vehicle) -> np.ndarray:
    return np.array([lj + aw for lj in (veh.lc, -veh.lc) for aw in (veh.a, -veh.a)])


def ride_system(veh: Vehicle, V: float, damper: YawDamper | None,
                c_eq: float | None = None) -> RideSystem:
    """The 15-DOF ride model at speed V, 17 with the frames' roll (module docstring).

    Parameters
    ----------
    veh : Vehicle
        The vehicle, with its roll data (:func:`check_roll`).
    V : float
        Speed [m/s].
    damper : YawDamper or None
        The yaw damper, linearised at rest (its slope c0; a card with free play carries
        nothing there, as in :func:`~dampfit.vehicle.hunting.max_real`).
    c_eq : float, optional
        Its linearised damping [N s/m], replacing the slope at rest.

    Returns
    -------
    RideSystem
        The state-space system.
    """
    check_roll(veh)
    # a card with free play carries nothing at the small strokes of random track (as at rest
    # in hunting.max_real, its series spring linearised to 0): the vehicle without it
    if damper is not None and damper.play > 0.0:
        damper = None
    frames = frames_roll(veh)
    nr = NR + (2 if frames else 0)
    irb = (NR, NR + 1)                      # the frames' roll, when they have it
    Ah = system_matrix(veh, V, damper, c_eq)
    nh = Ah.shape[0]
    nth = nh - 2 * NQ
    n = 2 * nr + nth
    idx = np.r_[np.arange(NQ), nr + np.arange(NQ), 2 * nr + np.arange(nth)].astype(int)
    A = np.zeros((n, n))
    A[np.ix_(idx, idx)] = Ah
    for r in range(NQ, nr):
        A[r, nr + r] = 1.0
    Md = np.r_[np.diag(mck(veh)[0]), veh.I_cx] if not frames else np.r_[
        np.diag(mck(veh)[0]), veh.I_cx, veh.I_bx, veh.I_bx]
    dK = np.zeros((nr, nr))
    dC = np.zeros((nr, nr))
    B0 = np.zeros((nr, 8))   # generalized force per unit u
    B1 = np.zeros((nr, 8))   # per unit u'

    def element(g, k, c, inputs, base=None):
        """e = g.q + sum s u_ch; F = -k g e - c g e' (base: hunting's part, already in A)."""
        gb = np.zeros(nr) if base is None else base
        dK[:] += k * (np.outer(g, g) - np.outer(gb, gb))
        dC[:] += c * (np.outer(g, g) - np.outer(gb, gb))
        for ch, sc in inputs:
            B0[:, ch] += -k * g * sc
            B1[:, ch] += -c * g * sc

    def frame_roll(j, g, coef):
        """The frame j's roll phi_b,j entering e with coef: a coordinate, or the mean of its
        wheelsets' cross-level (the frame rolling with the track)."""
        if frames:
            g[irb[j]] += coef
            return []
        return [(4 + i, 0.5 * coef) for i in (2 * j, 2 * j + 1)]

    h_cs = veh.h_c - veh.h_s
    for g14, k, c, xp, L, kind in suspension_terms(veh):
        if kind != "lateral":
            continue
        g0 = np.zeros(nr)
        g0[:NQ] = g14
        g = g0.copy()
        if xp == 0.0:            # secondary: carbody point y_c + x psi_c + h_cs phi_c above,
            j = 0 if L > 0 else 1  # frame point y_b - (h_s - h_b) phi_b below
            g[IRC] = -h_cs
            ins = frame_roll(j, g, -(veh.h_s - veh.h_b))
        else:                    # primary: frame point y_b + (h_b - r0) phi_b (e = y_w - ...)
            j = 0 if xp > 0 else 1
            ins = frame_roll(j, g, -(veh.h_b - veh.r0))
        element(g, k, c, ins, base=g0)
    k_roll = 2 * veh.k2z * veh.d2z ** 2 + veh.k_arb
    c_roll = 2 * veh.c2z * veh.d2z ** 2
    for j in range(2):           # secondary roll: phi_c - phi_b,j
        g = np.zeros(nr)
        g[IRC] = 1.0
        element(g, k_roll, c_roll, frame_roll(j, g, -1.0))
        if frames:               # primary roll: phi_b,j - phi_t,i per wheelset
            for i in (2 * j, 2 * j + 1):
                g = np.zeros(nr)
                g[irb[j]] = 1.0
                element(g, 2 * veh.k1z * veh.d1 ** 2, 2 * veh.c1z * veh.d1 ** 2,
                        [(4 + i, -1.0)])
            # weight on the rolled frame: the body's share on its air-spring seats
            # (h_s - h_b) above the frame's cg, and everything it carries on the primary
            # springs (h_b - r0) below it
            dK[irb[j], irb[j]] -= G_ACC * (0.5 * veh.m_c * (veh.h_s - veh.h_b) +
                                           (veh.m_b + 0.5 * veh.m_c) * (veh.h_b - veh.r0))
    dK[IRC, IRC] -= veh.m_c * G_ACC * h_cs
    ct = veh.contact()
    Kw = wheelset_terms(veh, V, ct)[0]
    for i in range(4):
        B0[iyw(i), i] += Kw[0, 0]
        B0[ipw(i), i] += Kw[1, 0]
        B0[iyw(i), 4 + i] += -ct.axle_load
    A[nr:2 * nr, :nr] -= dK / Md[:, None]
    A[nr:2 * nr, nr:2 * nr] -= dC / Md[:, None]
    B = np.zeros((n, 16))
    B[nr:2 * nr, :8] = B0 / Md[:, None]
    B[nr:2 * nr, 8:] = B1 / Md[:, None]
    positions = [("front bogie", veh.lc), ("mid-car", 0.0), ("rear bogie", -veh.lc)]
    h_f = veh.h_c - veh.h_floor
    C = np.zeros((3, n))
    D = np.zeros((3, 16))
    for r, (_name, x) in enumerate(positions):
        row = np.zeros(nr)
        row[0], row[1], row[IRC] = 1.0, x, h_f
        C[r] = row @ A[nr:2 * nr]
        D[r] = row @ B[nr:2 * nr]
        C[r, IRC] += G_ACC
    xw = _wheelset_x(veh)
    return RideSystem(A, B, C, D, (xw[0] - xw) / V, positions)


def frames_roll(veh: Vehicle) -> bool:
    """Whether the ride model gives the bogie frames their own roll: with ``[bogie]
    roll_inertia_kgm2`` and ``[primary] vertical_stiffness_n_per_m`` (else they roll with the
    track's cross-level).

    Parameters
    ----------
    veh : Vehicle
        The vehicle.

    Returns
    -------
    bool
        True when both are given.
    """
    return veh.I_bx is not None and veh.k1z is not None


def _channel_response(rs: RideSystem, w: np.ndarray, first: int, nch: int) -> np.ndarray:
    """Outputs per unit irregularity at the leading wheelset on channels first..first+3 (the
    four wheelsets, delayed), nch channels in all (B has u then u')."""
    n = rs.A.shape[0]
    e = np.exp(-1j * w[:, None] * rs.delays[None, :])          # (nf, 4)
    u = np.zeros((len(w), 2 * nch), dtype=complex)
    u[:, first:first + 4] = e
    u[:, nch + first:nch + first + 4] = 1j * w[:, None] * e
    rhs = u @ rs.B.T                                            # (nf, n)
    M = 1j * w[:, None, None] * np.eye(n)[None] - rs.A[None]
    X = np.linalg.solve(M, rhs[..., None])[..., 0]
    return X @ rs.C.T + u @ rs.D.T


def frequency_response(rs: RideSystem, f: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The outputs' transfer functions from the alignment and from the cross-level angle.

    Parameters
    ----------
    rs : RideSystem
        The system.
    f : ndarray
        Frequencies [Hz].

    Returns
    -------
    H_a, H_c : ndarray
        (len(f), 3) complex: acceleration per unit alignment [1/s^2] and per unit cross-level
        angle [m/s^2/rad] at the leading wheelset, the others delayed.
    """
    w = 2 * np.pi * np.asarray(f, dtype=float)
    return _channel_response(rs, w, 0, 8), _channel_response(rs, w, 4, 8)


def frequency_grid(rs: RideSystem, n_log: int = 400, n_peak: int = 41,
                   width: float = 6.0) -> np.ndarray:
    """The response grid: ``n_log`` logarithmic points over 0.1-30 Hz plus ``n_peak`` points
    over +-``width`` half-bandwidths |Re lambda| / (2 pi) of every mode of the band whose
    damping ratio is below 0.3.

    Parameters
    ----------
    rs : RideSystem
        The system.
    n_log, n_peak : int
        Points.
    width : float
        Half-bandwidths each side of a peak.

    Returns
    -------
    ndarray
        Increasing frequencies [Hz].
    """
    parts = [np.geomspace(F_LO, F_HI, n_log)]
    for lam in np.linalg.eigvals(rs.A):
        if lam.imag <= 0:
            continue
        fd, sig = lam.imag / (2 * np.pi), abs(lam.real) / (2 * np.pi)
        if F_LO < fd < F_HI and abs(lam.real) < 0.3 * abs(lam):
            parts.append(np.linspace(fd - width * sig, fd + width * sig, n_peak))
    f = np.unique(np.concatenate(parts))
    return f[(f >= F_LO) & (f <= F_HI)]


def spectra(rs: RideSystem, V: float, level: str = "low", f: np.ndarray | None = None,
            scale: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """The floor's lateral acceleration spectra at the three positions.

    Parameters
    ----------
    rs : RideSystem
        The system.
    V : float
        Speed [m/s].
    level : str
        ERRI level.
    f : ndarray, optional
        Frequencies [Hz]; default :func:`frequency_grid`.
    scale : float
        Factor on the irregularities' amplitude (the PSDs times its square).

    Returns
    -------
    f : ndarray
        Frequencies [Hz].
    S : ndarray
        (len(f), 3) one-sided PSDs [(m/s^2)^2/Hz].
    """
    if f is None:
        f = frequency_grid(rs)
    Ha, Hc = frequency_response(rs, f)
    Sa, Sc = track_psd_hz(f, V, level)
    S = (np.abs(Ha) ** 2 * Sa[:, None] + np.abs(Hc) ** 2 * Sc[:, None]) * scale ** 2
    return f, S


_VERTICAL_KEYS = (("I_cy", "[carbody] pitch_inertia_kgm2"),
                  ("I_by", "[bogie] pitch_inertia_kgm2"),
                  ("k1z", "[primary] vertical_stiffness_n_per_m"))


def vertical_missing(veh: Vehicle) -> list[str]:
    """The keys the vertical ride model needs that the vehicle does not give.

    Parameters
    ----------
    veh : Vehicle
        The vehicle.

    Returns
    -------
    list of str
        ``[section] key`` of each missing value (empty: the model can be built).
    """
    return [key for name, key in _VERTICAL_KEYS + _ROLL_KEYS if getattr(veh, name) is None]


def vertical_system(veh: Vehicle, V: float) -> RideSystem:
    r"""The vertical ride model at speed V: carbody and bogie frames in bounce and pitch
    (6 DOF, the carbody rigid), the wheelsets following the vertical profile z_v (rigid
    track), each delayed by its distance / V.

    q = [z_c, theta_c, z_b1, theta_b1, z_b2, theta_b2], z up, theta front-up (a point at x
    rises by x theta).  Secondary per bogie 2 k_2z, 2 c_2z between z_b,j and the carbody at
    x = +-l; primary per wheelset 2 k_1z, 2 c_1z between z_v,i and the frame at +-a; the
    body's weight on its pitched supports -m_c g h_cs (as in roll; the frames' share is below
    0.5 % of their pitch stiffness and left out).  Outputs: the floor's vertical acceleration
    z_c'' + x theta_c'' at the three positions, then its longitudinal acceleration
    h_f theta_c'' + g theta_c (the floor point h_f below the cg swinging with the pitch, and
    the gravity component an instrument pitching with the body reads; the body's surge
    relative to the constant speed is not modelled: no traction or coupler forces).

    Parameters
    ----------
    veh : Vehicle
        The vehicle with its vertical data (:func:`vertical_missing` empty).
    V : float
        Speed [m/s].

    Returns
    -------
    RideSystem
        A (12, 12), B (12, 8: z_v then z_v' at the four wheelsets), C and D (6 outputs).

    Raises
    ------
    VehicleError
        The vehicle lacks vertical data.
    """
    missing = vertical_missing(veh)
    if missing:
        raise VehicleError(f"vehicle {veh.name}: the vertical ride model needs "
                           f"{', '.join(missing)}")
    nq = 6
    Md = np.array([veh.m_c, veh.I_cy, veh.m_b, veh.I_by, veh.m_b, veh.I_by])
    K = np.zeros((nq, nq))
    Cm = np.zeros((nq, nq))
    B0 = np.zeros((nq, 4))
    B1 = np.zeros((nq, 4))
    for j, lj in enumerate((veh.lc, -veh.lc)):
        g = np.zeros(nq)
        g[0], g[1], g[2 + 2 * j] = -1.0, -lj, 1.0
        K += 2 * veh.k2z * np.outer(g, g)
        Cm += 2 * veh.c2z * np.outer(g, g)
        for w, aw in enumerate((veh.a, -veh.a)):
            i = 2 * j + w
            g = np.zeros(nq)
            g[2 + 2 * j], g[3 + 2 * j] = -1.0, -aw
            K += 2 * veh.k1z * np.outer(g, g)
            Cm += 2 * veh.c1z * np.outer(g, g)
            B0[:, i] -= 2 * veh.k1z * g          # e = z_v,i + g.q, F = -k g e - c g e'
            B1[:, i] -= 2 * veh.c1z * g
    K[1, 1] -= veh.m_c * G_ACC * (veh.h_c - veh.h_s)
    A = np.zeros((2 * nq, 2 * nq))
    A[:nq, nq:] = np.eye(nq)
    A[nq:, :nq] = -K / Md[:, None]
    A[nq:, nq:] = -Cm / Md[:, None]
    B = np.zeros((2 * nq, 8))
    B[nq:, :4] = B0 / Md[:, None]
    B[nq:, 4:] = B1 / Md[:, None]
    positions = [("front bogie", veh.lc), ("mid-car", 0.0), ("rear bogie", -veh.lc)]
    h_f = veh.h_c - veh.h_floor
    C = np.zeros((6, 2 * nq))
    D = np.zeros((6, 8))
    for r, (_name, x) in enumerate(positions):
        for row_i, row in ((r, np.r_[1.0, x, 0, 0, 0, 0]), (3 + r, np.r_[0, h_f, 0, 0, 0, 0])):
            C[row_i] = row @ A[nq:]
            D[row_i] = row @ B[nq:]
        C[3 + r, 1] += G_ACC
    xw = _wheelset_x(veh)
    return RideSystem(A, B, C, D, (xw[0] - xw) / V, positions)


def vertical_spectra(vs: RideSystem, V: float, level: str = "low",
                     f: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The floor's vertical and longitudinal acceleration spectra (:func:`vertical_system`).

    Parameters
    ----------
    vs : RideSystem
        The vertical system.
    V : float
        Speed [m/s].
    level : str
        ERRI level.
    f : ndarray, optional
        Frequencies [Hz]; default :func:`frequency_grid` of the system.

    Returns
    -------
    f : ndarray
        Frequencies [Hz].
    S_z, S_x : ndarray
        (len(f), 3) one-sided PSDs [(m/s^2)^2/Hz] at the three positions.
    """
    if f is None:
        f = frequency_grid(vs)
    w = 2 * np.pi * np.asarray(f, dtype=float)
    H = _channel_response(vs, w, 0, 4)
    Sv = erri_vertical_psd(w / V, level) * 2 * np.pi / V
    S = np.abs(H) ** 2 * Sv[:, None]
    return f, S[:, :3], S[:, 3:]


N_MV_NOTE = ("EN 12299's simplified method, N_MV = 6 sqrt(a_XP95^2 + a_YP95^2 + a_ZP95^2) per "
             "floor position (the largest given): a_P95 the 95th percentile of the 5 s rms of "
             "the W_d (x, y) and W_b (z) weighted floor accelerations, for stationary Gaussian "
             "responses from their spectra (0.1-30 Hz); y from the lateral model with roll, z "
             "from the rigid carbody's bounce and pitch on the bogies (no carbody bending), x "
             "from the pitch alone (no surge: constant speed, no coupler forces)")
N_MV_MISSING = ("not computed: EN 12299's N_MV needs the vertical and longitudinal floor "
                "accelerations, and the vertical model needs {keys}; a_yp95_wd_m_per_s2 is its "
                "lateral part (W_d-weighted, 95th percentile of the 5 s rms of a stationary "
                "Gaussian response)")
UNSTABLE_NOTE = ("above the linear critical speed: the vehicle hunts and the linear response to "
                 "the irregularity grows without bound; no comfort number")


def ride_at(veh: Vehicle, V: float, damper: YawDamper | None, level: str = "low",
            c_eq: float | None = None, keep_spectra: bool = False,
            vertical: bool = True) -> dict:
    """Sperling's Wz and the weighted rms at one speed (module docstring).

    Parameters
    ----------
    veh : Vehicle
        The vehicle (roll data required).
    V : float
        Speed [m/s].
    damper : YawDamper or None
        The yaw damper.
    level : str
        ERRI level ``"low"`` or ``"high"``.
    c_eq : float, optional
        The damper's linearised damping [N s/m] (default its slope at rest).
    keep_spectra : bool
        Add ``spectra`` (f and the PSDs) to the result.
    vertical : bool
        Also the vertical model and N_MV (when the vehicle has the data).

    Returns
    -------
    dict
        ``speed_m_per_s``, ``stable``, ``sperling_wz_lateral`` (the largest of the positions;
        ``None`` above the critical speed), ``n_mv`` (the largest of the positions; ``None``
        without the vertical data: see ``n_mv_note``), ``sperling_wz_vertical``,
        ``positions`` (name, x_m, rms_m_per_s2, sperling_wz_lateral, a_yp95_wd_m_per_s2 and
        with the vertical model rms_vertical_m_per_s2, sperling_wz_vertical,
        a_zp95_wb_m_per_s2, a_xp95_wd_m_per_s2, n_mv), ``level``, ``frequency_points``,
        ``note``.
    """
    rs = ride_system(veh, V, damper, c_eq)
    missing = vertical_missing(veh)
    row = {"speed_m_per_s": float(V), "level": level, "stable": rs.stable(),
           "sperling_wz_lateral": None, "n_mv": None,
           "n_mv_note": N_MV_MISSING.format(keys=", ".join(missing)) if missing else
           N_MV_NOTE, "sperling_wz_vertical": None,
           "positions": [], "frequency_points": 0, "note": None,
           "damper_linearisation": "the card's slope at rest (small strokes; a card with free "
                                   "play carries nothing)"}
    if not row["stable"]:
        row["note"] = UNSTABLE_NOTE
        return row
    f, S = spectra(rs, V, level)
    row["frequency_points"] = int(len(f))
    for r, (name, x) in enumerate(rs.positions):
        row["positions"].append({
            "name": name, "x_m": float(x),
            "rms_m_per_s2": float(math.sqrt(np.trapezoid(S[:, r], f))),
            "sperling_wz_lateral": sperling_wz(f, S[:, r]),
            "a_yp95_wd_m_per_s2": p95_weighted(f, S[:, r])})
    row["sperling_wz_lateral"] = max(p["sperling_wz_lateral"] for p in row["positions"])
    if keep_spectra:
        row["spectra"] = {"f_hz": f.tolist(), "psd": {p["name"]: S[:, r].tolist()
                                                      for r, p in enumerate(row["positions"])}}
    if vertical and not missing:
        fv, Sz, Sx = vertical_spectra(vertical_system(veh, V), V, level)
        for r, p in enumerate(row["positions"]):
            az = p95_weighted(fv, Sz[:, r], weight=wb_weight)
            ax = p95_weighted(fv, Sx[:, r])
            p.update({"rms_vertical_m_per_s2": float(math.sqrt(np.trapezoid(Sz[:, r], fv))),
                      "sperling_wz_vertical": sperling_wz(fv, Sz[:, r], "vertical"),
                      "a_zp95_wb_m_per_s2": az, "a_xp95_wd_m_per_s2": ax,
                      "n_mv": 6 * math.sqrt(ax ** 2 + p["a_yp95_wd_m_per_s2"] ** 2 + az ** 2)})
        row["n_mv"] = max(p["n_mv"] for p in row["positions"])
        row["sperling_wz_vertical"] = max(p["sperling_wz_vertical"] for p in row["positions"])
    return row


def ride_map(veh: Vehicle, damper: YawDamper, V: float, conicities, dampings,
             level: str = "low") -> dict:
    """Wz (the largest of the three positions) over equivalent conicity x the yaw damper's
    linearised damping c_eq at one speed.

    Parameters
    ----------
    veh : Vehicle
        The vehicle.
    damper : YawDamper
        The card's damper (its series and parallel stiffness kept, its damping replaced).
    V : float
        Speed [m/s].
    conicities, dampings : sequence of float
        The axes [-] and [N s/m].
    level : str
        ERRI level.

    Returns
    -------
    dict
        ``speed_m_per_s``, ``conicity``, ``c_eq_ns_per_m``, ``wz`` (rows by conicity, ``None``
        where unstable), ``level``, ``elapsed_s``.
    """
    import time

    t0 = time.perf_counter()
    wz = []
    for lam in conicities:
        v2 = replace(veh, conicity=float(lam))
        wz.append([ride_at(v2, V, damper, level, c_eq=float(c),
                           vertical=False)["sperling_wz_lateral"] for c in dampings])
    return {"speed_m_per_s": float(V), "conicity": [float(x) for x in conicities],
            "c_eq_ns_per_m": [float(c) for c in dampings], "wz": wz, "level": level,
            "elapsed_s": time.perf_counter() - t0}


def damping_sweep(veh: Vehicle, damper: YawDamper, V: float, name: str, values,
                  level: str = "low") -> list[tuple[float, float | None]]:
    """Wz against one of the card's parameters (rebuilt with it changed).

    Parameters
    ----------
    veh : Vehicle
        The vehicle.
    damper : YawDamper
        The card's damper.
    V : float
        Speed [m/s].
    name : str
        The parameter (e.g. ``c`` of the equivalent model).
    values : sequence of float
        Its values [SI].
    level : str
        ERRI level.

    Returns
    -------
    list of tuple
        (value, Wz or ``None`` when unstable).
    """
    from dampfit.vehicle.hunting import with_values

    return [(float(v), ride_at(veh, V, with_values(damper, {name: float(v)}), level,
                               vertical=False)["sperling_wz_lateral"]) for v in values]

