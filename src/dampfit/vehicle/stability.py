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

**Curving** (:func:`curve_transition`): entering a curve of radius R, the bogie turns against
the carbody by l / R; over a transition of length L at speed V that relative yaw ramps in
L / V, and each damper is driven with the stroke d_y psi(t) through the card's **nonlinear**
kernel (so FSD and position by-passes act); peak, mean and end force, peak stroke, and the
bogie yaw moment n d_y F.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from dampfit.models.params import ModelError

G_ACC = 9.80665


class VehicleError(ModelError):
    """A vehicle file or option that cannot be used."""


# ---------------------------------------------------------------------------------------------
# Kalker's coefficients and the Hertz contact
# ---------------------------------------------------------------------------------------------
# Kalker's creepage and spin coefficients of the linear theory for elliptical contacts: Table E.3
# of J.J. Kalker, "Three-dimensional elastic bodies in rolling contact", Kluwer 1990 (the 1967
# thesis's table), as carried by the open-source CONTACT code of Vollebregt & Kalker
# (github.com/eve70a/CONTACT, src/m_hertz.f90, subroutine linrol).  Rows g = 0.1, 0.2, ... 1.0;
# columns nu = 0, 0.25, 0.5.  "a<b": g = a/b (a the semi-axis along the rolling direction);
# "a>b": g = b/a.  At g = 1 the two halves meet (the circle).
KALKER_G = np.round(np.arange(1, 11) * 0.1, 1)
KALKER_NU = np.array([0.0, 0.25, 0.5])
KALKER_TABLE = {
    "a<b": {
        "C11": [[2.51, 3.31, 4.85], [2.59, 3.37, 4.81], [2.68, 3.44, 4.80], [2.78, 3.53, 4.82],
                [2.88, 3.62, 4.83], [2.98, 3.72, 4.91], [3.09, 3.81, 4.97], [3.19, 3.91, 5.05],
                [3.29, 4.01, 5.12], [3.40, 4.12, 5.20]],
        "C22": [[2.51, 2.52, 2.53], [2.59, 2.63, 2.66], [2.68, 2.75, 2.81], [2.78, 2.88, 2.98],
                [2.88, 3.01, 3.14], [2.98, 3.14, 3.31], [3.09, 3.28, 3.48], [3.19, 3.41, 3.65],
                [3.29, 3.54, 3.82], [3.40, 3.67, 3.98]],
        "C23": [[0.334, 0.473, 0.731], [0.483, 0.603, 0.809], [0.607, 0.715, 0.889],
                [0.720, 0.823, 0.977], [0.827, 0.929, 1.07], [0.930, 1.03, 1.18],
                [1.03, 1.14, 1.29], [1.13, 1.25, 1.40], [1.23, 1.36, 1.51], [1.33, 1.47, 1.63]],
    },
    "a>b": {
        "C11": [[10.7, 11.7, 12.9], [6.96, 7.78, 8.82], [5.57, 6.34, 7.34], [4.84, 5.57, 6.57],
                [4.37, 5.10, 6.11], [4.06, 4.78, 5.80], [3.82, 4.54, 5.58], [3.65, 4.36, 5.42],
                [3.51, 4.22, 5.30], [3.40, 4.12, 5.20]],
        "C22": [[10.7, 12.8, 16.0], [6.96, 8.14, 9.79], [5.57, 6.40, 7.51], [4.84, 5.48, 6.31],
                [4.37, 4.90, 5.56], [4.06, 4.50, 5.04], [3.82, 4.21, 4.67], [3.65, 3.99, 4.39],
                [3.51, 3.81, 4.16], [3.40, 3.67, 3.98]],
        "C23": [[12.2, 14.6, 18.0], [5.72, 6.63, 7.89], [3.79, 4.32, 5.01], [2.88, 3.24, 3.70],
                [2.35, 2.62, 2.96], [2.01, 2.23, 2.50], [1.76, 1.95, 2.18], [1.58, 1.75, 1.94],
                [1.44, 1.59, 1.77], [1.33, 1.47, 1.63]],
    },
}


def kalker_coefficients(a_over_b: float, nu: float) -> dict:
    """Kalker's C11, C22, C23 [-] at the contact's semi-axis ratio a/b (a along the rolling
    direction) and Poisson's ratio: linear in g = min(a/b, b/a) between the table's rows and
    linear in nu between its columns (0, 0.25, 0.5).  Outside 0.1 <= g and 0 <= nu <= 0.5 the
    table does not reach: refused."""
    if not (a_over_b > 0 and math.isfinite(a_over_b)):
        raise VehicleError(f"contact semi-axis ratio a/b = {a_over_b}: expected a positive number")
    if not 0.0 <= nu <= 0.5:
        raise VehicleError(f"Poisson's ratio {nu}: Kalker's table covers 0 to 0.5")
    case, g = ("a<b", a_over_b) if a_over_b <= 1.0 else ("a>b", 1.0 / a_over_b)
    if g < 0.1 - 1e-12:
        raise VehicleError(f"contact semi-axis ratio a/b = {a_over_b:.3g}: Kalker's table covers "
                           "0.1 <= a/b <= 10")
    out = {}
    for name, rows in KALKER_TABLE[case].items():
        t = np.asarray(rows)
        col = [float(np.interp(g, KALKER_G, t[:, j])) for j in range(3)]
        out[name] = float(np.interp(nu, KALKER_NU, col))
    return out


def _ellip(m: float) -> tuple[float, float]:
    from scipy.special import ellipe, ellipk

    return float(ellipk(m)), float(ellipe(m))


def hertz_ellipse(N: float, A: float, B: float, E_star: float) -> tuple[float, float]:
    r"""Semi-axes (a, b) [m] of the Hertz contact ellipse, a along the rolling direction (x),
    for the normal load N [N], the relative curvatures A (x) and B (y) [1/m] (Johnson,
    Contact Mechanics 1985, §4.2: A + B = (1/R'_x + 1/R''_x + 1/R'_y + 1/R''_y) / 2) and the
    contact modulus E* [Pa] (1/E* = (1 - nu1^2)/E1 + (1 - nu2^2)/E2).  With the major semi-axis
    along the smaller curvature, e^2 = 1 - (minor/major)^2 solves

    .. math:: \frac{B_{max}}{A_{min}} = \frac{E(e)/(1-e^2) - K(e)}{K(e) - E(e)},
              \qquad a_{major}^3 = \frac{3 N (K(e) - E(e))}{2\pi e^2 E^* A_{min}}

    (K, E complete elliptic integrals of parameter e^2); the circle (A = B) is
    a^3 = 3 N R / (4 E*), R = 1 / (2A)."""
    from scipy.optimize import brentq

    if N <= 0 or A <= 0 or B <= 0 or E_star <= 0:
        raise VehicleError("Hertz contact: load, curvatures and modulus must be positive "
                           f"(N = {N}, A = {A}, B = {B}, E* = {E_star})")
    lo, hi = min(A, B), max(A, B)
    ratio = hi / lo
    if ratio - 1.0 < 1e-9:
        r = (3 * N / (8 * E_star * lo)) ** (1 / 3)
        return r, r

    def f(m):
        K, E = _ellip(m)
        return (E / (1 - m) - K) / (K - E) - ratio

    m = brentq(f, 1e-12, 1 - 1e-14, xtol=1e-15, rtol=1e-13)
    K, E = _ellip(m)
    major = (3 * N * (K - E) / (2 * math.pi * m * E_star * lo)) ** (1 / 3)
    minor = major * math.sqrt(1 - m)
    return (major, minor) if A <= B else (minor, major)


@dataclass(frozen=True)
class Contact:
    """The linearised wheel-rail contact of one wheel (creep coefficients) and of one
    wheelset (gravitational stiffness, spin coupling)."""
    f11: float            # longitudinal creep coefficient [N]
    f22: float            # lateral creep coefficient [N]
    f23: float            # lateral/spin creep coefficient [N m]
    eps_g: float          # (delta_L - delta_R) / (2 y), contact angles in the track frame [1/m]
    eps_s: float          # the same relative to the wheelset (spin creepage) [1/m]
    axle_load: float      # W, the static load of one wheelset on the rails [N]
    info: dict

    @property
    def k_grav(self) -> float:
        """Lateral gravitational stiffness of a wheelset, W eps_g [N/m]."""
        return self.axle_load * self.eps_g

    def scaled(self, factor: float) -> "Contact":
        """The creep coefficients times ``factor`` (the geometry unchanged)."""
        return replace(self, f11=self.f11 * factor, f22=self.f22 * factor,
                       f23=self.f23 * factor)


# ---------------------------------------------------------------------------------------------
# the vehicle
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Vehicle:
    name: str
    m_c: float            # carbody mass [kg]
    I_c: float            # carbody yaw inertia [kg m^2]
    m_b: float            # bogie frame mass [kg]
    I_b: float            # bogie frame yaw inertia [kg m^2]
    a: float              # half wheelbase [m]
    lc: float             # half bogie-centre distance [m]
    m_w: float            # wheelset mass [kg]
    I_w: float            # wheelset yaw inertia [kg m^2]
    r0: float             # rolling radius [m]
    b: float              # half distance of the rolling circles [m]
    k1x: float            # primary longitudinal stiffness per axle box [N/m]
    k1y: float            # primary lateral stiffness per axle box [N/m]
    d1: float             # primary half-spacing [m]
    k2x: float            # secondary longitudinal stiffness per side [N/m]
    k2y: float            # secondary lateral stiffness per side [N/m]
    c2y: float            # secondary lateral damping per side [N s/m]
    d2: float             # secondary half-spacing [m]
    n_dampers: int        # yaw dampers per bogie
    dy: float             # yaw damper half-spacing [m]
    conicity: float
    rail_radius: float = 0.3
    G: float = 8.0e10
    nu: float = 0.28
    c11: float | None = None   # given Kalker coefficients (else from the table at a/b, nu)
    c22: float | None = None
    c23: float | None = None
    f11: float | None = None   # given creep coefficients [N] (else from Hertz + Kalker)
    f22: float | None = None
    f23: float | None = None   # [N m]
    wheel_profile_radius: float | None = None  # equivalent circular-arc tread radius [m]
    creep_factor: float = 1.0  # Kalker's coefficients times this (contamination, roughness)
    flange_clearance: float | None = None      # lateral play to flange contact [m]
    profiles: dict | None = None    # [profiles] of the vehicle file: wheel, rail, track
    profile_geometry: dict | None = None       # from the profiles' contact tables
    source: str = ""
    assumptions: dict = field(default_factory=dict)

    @property
    def wheel_load(self) -> float:
        """Static wheel load [N]: the whole vehicle over eight wheels."""
        return (self.m_c + 2 * self.m_b + 4 * self.m_w) * G_ACC / 8.0

    def contact_geometry(self) -> dict:
        r"""The contact-angle parameters of equivalent circular-arc profiles: a wheel tread
        of lateral radius R_w on a rail head of radius R_r < R_w, centred contact angle
        delta_0, rolling radius r0, contact points at +-b.  The linearisation follows
        Wickens (Proc. IMechE 180 (3F), 1965; Fundamentals of Rail Vehicle Dynamics 2003),
        Garg & Dukkipati (Dynamics of Railway Vehicle Systems 1984, ch. 3) and Iwnicki (ed.),
        Handbook of Railway Vehicle Dynamics 2006 (wheel-rail contact geometry), written
        out here in this model's symbols.  Small angles, first order in y [m], D = R_w - R_r:

        * the contact normal is the line through the two arc centres, D apart.  The wheelset
          moves by y and rolls by phi; the left wheel arc's centre, r0 + R_w below the axle,
          moves against the rail arc's centre by y + phi (r0 + R_w), so
          delta_L,R = delta_0 +- (y + phi (r0 + R_w)) / D;
        * roll: each wheel-arc centre sits on a circle of radius D about its rail-arc centre,
          so it drops (left) or rises (right) by delta_0 (y + phi (r0 + R_w)); the centres
          are at +-(b + R_w delta_0), so phi (b + R_w delta_0) = delta_0 (y + phi (r0 + R_w)):

        .. math:: \frac{\phi}{y} = \frac{\delta_0}{b - \delta_0 r_0}, \qquad
                  \varepsilon_g = \frac{\delta_L - \delta_R}{2 y}
                  = \frac{1 + (\phi/y)(r_0 + R_w)}{R_w - R_r}
                  = \frac{b + \delta_0 R_w}{(R_w - R_r)(b - \delta_0 r_0)},

        * the wheel sees the normal turned by delta - phi against its own frame (spin
          creepage, what the rotation V/r0 sees), and its rolling radius follows the arc
          along that angle, r_L,R = r0 +- R_w delta_0 (delta - phi - delta_0):

        .. math:: \varepsilon_s = \varepsilon_g - \frac{\phi}{y}
                  = \frac{b + \delta_0 R_r}{(R_w - R_r)(b - \delta_0 r_0)}, \qquad
                  \lambda = \frac{r_L - r_R}{2 y} = R_w \delta_0 \varepsilon_s
                  = \frac{\delta_0 R_w (b + \delta_0 R_r)}{(R_w - R_r)(b - \delta_0 r_0)}.

        eps_g [1/m] is in the track frame (the lateral components of the wheel loads:
        gravitational stiffness W eps_g), eps_s [1/m] relative to the wheelset.  The roll is
        delta_0 / (b - delta_0 r0), not lambda / b: the wheelset rolls with the arc centres,
        not with the rolling-radius difference (about 6 times less for the preset).  These
        are checked against the exact contact search of models.wheelrail on two arc profiles
        (tests/models/test_vehicle_contact.py).

        The arcs are one consistent geometry: the vehicle's conicity lambda is the arcs'
        own, and delta_0 follows from it (the positive root of
        R_w R_r delta_0^2 + (R_w b + lambda D r0) delta_0 - lambda D b = 0), so a change of
        the conicity (--conicity, the sensitivity table) or of R_w moves delta_0.  Without a
        tread radius (coned wheels on knife-edge rails, the old model) eps_g = eps_s = 0.

        With profiles (:func:`with_profiles`) eps_g and eps_s are those of the profiles'
        contact tables, harmonically linearised at the amplitude given
        (:mod:`models.wheelrail`), and the equivalent arcs are not used."""
        if self.profile_geometry:
            g = self.profile_geometry
            return {"profile": g["on_profiles"], "eps_g_per_m": g["eps_g_per_m"],
                    "eps_s_per_m": g["eps_s_per_m"], "delta0_rad": g["contact_angle_rad"],
                    "roll_per_m": g.get("roll_per_m"),
                    "formula": "eps_g = H_A[tan g_L - tan g_R]/2, eps_s = H_A[(g_L - g_R)/2 - "
                               "phi], H_A the first-harmonic gain at the amplitude A "
                               "(models/wheelrail.py)"}
        R_w, R_r = self.wheel_profile_radius, self.rail_radius
        lam, b, r0 = self.conicity, self.b, self.r0
        if not R_w:
            return {"profile": "coned wheels on knife-edge rails: no gravitational stiffness, "
                               "no spin creepage change", "eps_g_per_m": 0.0, "eps_s_per_m": 0.0,
                    "delta0_rad": lam, "roll_per_m": lam / b}
        if R_w <= R_r:
            raise VehicleError(f"wheel_profile_radius_m = {R_w}: the equivalent tread radius "
                               f"must exceed the rail head radius {R_r} m")
        D = R_w - R_r
        qa, qb, qc = R_w * R_r, R_w * b + lam * D * r0, -lam * D * b
        delta0 = 2 * -qc / (qb + math.sqrt(qb * qb - 4 * qa * qc))   # the positive root
        if not 0 < delta0 * r0 < 0.5 * b:
            raise VehicleError(f"conicity {lam:g} on arcs {R_w:g} m / {R_r:g} m: no small "
                               "centred contact angle gives it")
        roll = delta0 / (b - delta0 * r0)
        eps_g = (1.0 + roll * (r0 + R_w)) / D
        return {"profile": f"equivalent circular arcs: wheel tread {R_w:g} m on rail head "
                           f"{R_r:g} m", "eps_g_per_m": eps_g,
                "eps_s_per_m": eps_g - roll, "delta0_rad": delta0, "roll_per_m": roll,
                "formula": "phi/y = delta0 / (b - delta0 r0), eps_g = (1 + (phi/y) (r0 + "
                           "R_w)) / (R_w - R_r), eps_s = eps_g - phi/y, lambda = R_w delta0 "
                           "eps_s (delta0 solved from lambda)"}

    def contact(self) -> Contact:
        """Creep coefficients (Hertz ellipse + Kalker's table) and the contact geometry."""
        N = self.wheel_load
        geo = self.contact_geometry()
        E = 2 * self.G * (1 + self.nu)
        E_star = E / (2 * (1 - self.nu ** 2))       # two steel bodies
        A = 1 / (2 * self.r0)                       # rolling direction: the wheel's radius
        B = 1 / (2 * self.rail_radius)              # lateral: the rail head (the tread is
        a, bb = hertz_ellipse(N, A, B, E_star)      # straight at the centred contact)
        kal = kalker_coefficients(a / bb, self.nu)
        c = {"C11": self.c11 or kal["C11"], "C22": self.c22 or kal["C22"],
             "C23": self.c23 or kal["C23"]}
        ab = a * bb
        cf = self.creep_factor
        f11 = self.f11 or cf * self.G * ab * c["C11"]
        f22 = self.f22 or cf * self.G * ab * c["C22"]
        f23 = self.f23 if self.f23 is not None else cf * self.G * ab ** 1.5 * c["C23"]
        info = {"given": bool(self.f11 and self.f22), "wheel_load_n": N,
                "semi_axes_m": [a, bb], "contact_radius_m": math.sqrt(ab),
                "a_over_b": a / bb, "poisson_ratio": self.nu,
                "kalker": c, "kalker_from_table": kal, "creep_factor": cf,
                "formula": "f11 = G a b C11, f22 = G a b C22, f23 = G (a b)^1.5 C23 (times "
                           "the creep factor); a, b of the Hertz ellipse from the wheel load, "
                           "A = 1/(2 r0), B = 1/(2 R_rail); C_ij from Kalker's table (1990, "
                           "Table E.3) at a/b and nu", **geo}
        return Contact(f11, f22, f23, geo["eps_g_per_m"], geo["eps_s_per_m"], 2 * N, info)

    def creep(self) -> tuple[float, float, dict]:
        """(f11, f22) [N] and how they were obtained (with f23 and the geometry)."""
        ct = self.contact()
        return ct.f11, ct.f22, {**ct.info, "f23_nm": ct.f23,
                                "gravitational_stiffness_n_per_m": ct.k_grav}


_KEYS = {  # (section, key) -> field
    ("carbody", "mass_kg"): "m_c", ("carbody", "yaw_inertia_kgm2"): "I_c",
    ("bogie", "mass_kg"): "m_b", ("bogie", "yaw_inertia_kgm2"): "I_b",
    ("bogie", "half_wheelbase_m"): "a", ("bogie", "half_bogie_distance_m"): "lc",
    ("wheelset", "mass_kg"): "m_w", ("wheelset", "yaw_inertia_kgm2"): "I_w",
    ("wheelset", "rolling_radius_m"): "r0", ("wheelset", "half_rolling_distance_m"): "b",
    ("primary", "longitudinal_stiffness_n_per_m"): "k1x",
    ("primary", "lateral_stiffness_n_per_m"): "k1y", ("primary", "half_spacing_m"): "d1",
    ("secondary", "longitudinal_stiffness_n_per_m"): "k2x",
    ("secondary", "lateral_stiffness_n_per_m"): "k2y",
    ("secondary", "lateral_damping_ns_per_m"): "c2y", ("secondary", "half_spacing_m"): "d2",
    ("yaw_damper", "per_bogie"): "n_dampers", ("yaw_damper", "half_spacing_m"): "dy",
    ("contact", "conicity"): "conicity", ("contact", "rail_head_radius_m"): "rail_radius",
    ("contact", "shear_modulus_pa"): "G", ("contact", "poisson_ratio"): "nu",
    ("contact", "kalker_c11"): "c11", ("contact", "kalker_c22"): "c22",
    ("contact", "f11_n"): "f11", ("contact", "f22_n"): "f22",
    ("contact", "kalker_c23"): "c23", ("contact", "f23_nm"): "f23",
    ("contact", "wheel_profile_radius_m"): "wheel_profile_radius",
    ("contact", "creep_factor"): "creep_factor",
    ("wheelset", "flange_clearance_m"): "flange_clearance",
}
_PROFILE_KEYS = {"wheel": str, "rail": str, "amplitude_mm": float, "gauge_mm": float,
                 "back_to_back_mm": float, "inclination": float}
_OPTIONAL = {"rail_radius", "G", "nu", "c11", "c22", "c23", "f11", "f22", "f23",
             "wheel_profile_radius", "creep_factor", "flange_clearance"}
PRESETS = {"coach-003": "coach-003.toml", "coach-003-s1002": "coach-003-s1002.toml"}


def load_vehicle(ref: str) -> Vehicle:
    """A preset name (``coach-003``) or a vehicle TOML file (units in the key names, as the
    presets in ``dampfit/vehicle/presets/`` show)."""
    from pathlib import Path

    from dampfit.common import tomlcheck

    if ref in PRESETS:
        from importlib.resources import files

        text = files("dampfit.vehicle").joinpath("presets", PRESETS[ref]).read_text("utf-8")
        where = f"preset {ref}"
        doc = tomlcheck.loads(text, where, VehicleError)
    else:
        p = Path(ref)
        if not p.is_file():
            raise VehicleError(f"{ref}: neither a vehicle preset ({', '.join(PRESETS)}) nor a "
                               "file")
        where = str(p)
        doc = tomlcheck.read(p, VehicleError, "vehicle file")
    vals: dict = {}
    known = {s for s, _ in _KEYS} | {"assumptions", "profiles"}
    for sec in doc:
        if isinstance(doc[sec], dict) and sec not in known:
            raise VehicleError(f"{where}: unknown section [{sec}]; sections: "
                               f"{', '.join(sorted(known))}")
    for (sec, key), name in _KEYS.items():
        if key in doc.get(sec, {}):
            vals[name] = tomlcheck.number(doc[sec][key], f"{where}: [{sec}]", key, VehicleError,
                                          nonnegative=True)
    for sec, table in doc.items():
        if isinstance(table, dict) and sec == "profiles":
            for key, v in table.items():
                want = _PROFILE_KEYS.get(key)
                if want is None:
                    raise VehicleError(f"{where}: [profiles] {key}: unknown key; keys: "
                                       f"{', '.join(_PROFILE_KEYS)}")
                if want is not str:
                    tomlcheck.number(v, f"{where}: [profiles]", key, VehicleError, positive=True)
                elif not isinstance(v, str):
                    raise VehicleError(f"{where}: [profiles] {key} = {tomlcheck.show(v)}: "
                                       "expected a profile name or file")
            if not {"wheel", "rail"} <= set(table):
                raise VehicleError(f"{where}: [profiles] needs both wheel and rail")
        elif isinstance(table, dict) and sec != "assumptions":
            for key in table:
                if (sec, key) not in _KEYS:
                    raise VehicleError(f"{where}: [{sec}] {key}: unknown key (units go in the "
                                       "name, e.g. mass_kg)")
    missing = [f"[{s}] {k}" for (s, k), n in _KEYS.items() if n not in vals and n not in _OPTIONAL]
    if missing:
        raise VehicleError(f"{where}: missing {', '.join(missing)}")
    vals["n_dampers"] = int(vals["n_dampers"])
    for n, v in vals.items():
        if v < 0 or (v == 0 and n not in ("c2y", "k2x", "k2y", "f11", "f22", "f23",
                                          "wheel_profile_radius")):
            raise VehicleError(f"{where}: {n} = {v}: must be positive")
    if not vals.get("wheel_profile_radius"):
        vals["wheel_profile_radius"] = None
    veh = Vehicle(name=str(doc.get("name", Path(ref).stem)), source=str(doc.get("source", "")),
                  assumptions=dict(doc.get("assumptions", {})),
                  profiles=dict(doc["profiles"]) if "profiles" in doc else None, **vals)
    if veh.profiles:
        try:
            veh = with_profiles(veh)[0]
        except ModelError as exc:
            raise VehicleError(f"{where}: [profiles]: {exc}") from None
    return veh


def _tables(wheel: str, rail: str, gauge: float, b2b: float, inclination: float, r0: float,
            step: float = 1e-4, _cache: dict = {}):  # noqa: B006 (a cache on purpose)
    from dampfit.vehicle import wheelrail as WR

    key = (wheel, rail, gauge, b2b, inclination, r0, step)
    if key not in _cache:
        track = WR.Track(gauge, b2b, inclination, r0)
        _cache[key] = WR.contact_tables(WR.get_profile(wheel, "wheel"),
                                        WR.get_profile(rail, "rail"), track, step=step)
    return _cache[key]


def with_profiles(veh: Vehicle, wheel: str | None = None, rail: str | None = None,
                  amplitude: float | None = None, step: float = 1e-4):
    """The vehicle with its wheel/rail geometry from the profiles (built-in names or point
    files; default the vehicle file's [profiles]) at the wheelset amplitude [m] (default the
    file's amplitude_mm, else 3 mm): the equivalent conicity, the contact-angle parameters
    eps_g and eps_s, the centred rolling radius r0 and half contact distance b, and the flange
    clearance replace the vehicle's (its equivalent-arc tread radius is no longer used).
    Returns (vehicle, contact tables)."""
    spec = dict(veh.profiles or {})
    if wheel is not None:
        spec["wheel"] = wheel
    if rail is not None:
        spec["rail"] = rail
    if not spec.get("wheel") or not spec.get("rail"):
        raise VehicleError("profiles: a wheel and a rail profile are needed")
    A = amplitude if amplitude is not None else spec.get("amplitude_mm", 3.0) * 1e-3
    gauge = spec.get("gauge_mm", 1435.0) * 1e-3
    b2b = spec.get("back_to_back_mm", 1360.0) * 1e-3
    inc = spec.get("inclination", 40.0)
    # the taping-line radius: the file's nominal r0 (the tables give the centred one)
    r_nom = (veh.profile_geometry or {}).get("nominal_rolling_radius_m", veh.r0)
    from dampfit.vehicle.wheelrail import ProfileError

    try:
        tab = _tables(spec["wheel"], spec["rail"], gauge, b2b, inc, r_nom, step)
    except ProfileError as exc:
        raise VehicleError(f"profiles: {exc}") from None
    if tab.flange_clearance is not None and A > tab.flange_clearance:
        raise VehicleError(f"amplitude {A * 1e3:g} mm: beyond the flange clearance "
                           f"{tab.flange_clearance * 1e3:.2f} mm of {tab.wheel}/{tab.rail}; the "
                           "linear contact does not hold there")
    try:
        lin = tab.linear(A, 2 * veh.wheel_load)
    except ProfileError as exc:
        raise VehicleError(f"profiles: {exc}") from None
    on = (f"{tab.wheel} wheel on {tab.rail} rail, inclination "
          + (f"1:{inc:g}" if inc else "none") + f", gauge {gauge * 1e3:g} mm, flange backs "
          f"{b2b * 1e3:g} mm apart, linearised at {A * 1e3:g} mm")
    geo = {"on_profiles": on, "wheel": spec["wheel"], "rail": spec["rail"],
           "track_gauge_m": gauge, "flange_back_spacing_m": b2b, "rail_inclination": inc,
           "nominal_rolling_radius_m": r_nom, "grid_step_m": step, **lin,
           "contact_jumps_m": tab.info.get("contact_jumps_m"),
           "creep_note": "the Hertz ellipse (creep coefficients) still takes the rail head "
                         "radius rail_head_radius_m and a straight tread; the lateral radii "
                         "at the centred contact are given for reference"}
    v2 = replace(veh, conicity=lin["conicity"], r0=lin["rolling_radius_m"],
                 b=lin["half_contact_distance_m"], flange_clearance=tab.flange_clearance,
                 profiles=spec, profile_geometry=geo)
    return v2, tab


# ---------------------------------------------------------------------------------------------
# the yaw damper from a card
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class YawDamper:
    """The card as the linear model sees it: series stiffness (None: a rigid rod) and the
    law's equivalent damping c_eq(v_a)."""
    name: str
    k_s: float | None
    c0: float                       # slope at rest [N s/m]
    law: object = None              # v -> force (law + friction), None: linear c0
    model: object = None
    values: dict = field(default_factory=dict)
    play: float = 0.0               # free play, half-width [m] (in series with k_s)
    k_par: float = 0.0              # stiffness at the piston node [N/m] (gas k_gas, oil k_c):
    #                                 across the dashpot behind k_s, across all of a rigid card

    def k_eq(self, X: float | None) -> float:
        """Describing function of the series spring with its free play at the stroke
        amplitude X across them [m] (the spring alone when there is no play)."""
        if self.k_s is None or self.play <= 0.0:
            return self.k_s or 0.0
        if X is None or X <= self.play:
            return 0.0
        r = self.play / X
        return float(self.k_s * (1.0 - 2.0 / np.pi * (np.arcsin(r) + r * np.sqrt(1.0 - r * r))))

    def c_eq(self, v_a: float | None) -> float:
        if self.law is None or not v_a or v_a <= 0:
            return self.c0
        th = (np.arange(128) + 0.5) * (2 * np.pi / 128)
        s = np.sin(th)
        return float(np.mean(self.law(v_a * s) * s) * 2.0 / v_a)


def yaw_damper(model=None, values: dict | None = None, name: str = "") -> YawDamper | None:
    """The yaw damper of a card's model and values (None for 'no damper')."""
    if model is None:
        return None
    from dampfit.models.compose import get_model
    from dampfit.models.simulation import quasi_static_force

    m = get_model(model)
    vals = {**m.defaults(), **(values or {})}
    spec = m.compile(vals)
    from dampfit.models import kernel as K

    p = spec.p
    k_s = None if spec.rigid else 0.5 * (p[K.P_KT] + p[K.P_KC])

    def law(v):
        return quasi_static_force(spec, np.asarray(v, dtype=float))

    # slope at rest (across a friction ramp or sigmoid: over +-0.1 mm/s)
    h = 1e-4 if (p[K.P_FC] or p[K.P_FCC]) else 1e-6
    c0 = float((law(np.array([h]))[0] - law(np.array([-h]))[0]) / (2 * h))
    # (a model refuses a free play without a series stiffness to sit in)
    return YawDamper(name or m.name, k_s, c0, law, m, vals, float(p[K.P_PLAY]),
                     float(p[K.P_KPAR]))


# ---------------------------------------------------------------------------------------------
# the linear model
# ---------------------------------------------------------------------------------------------
NQ = 14  # y_c, psi_c, (y_b, psi_b) x 2, y_w x 4, psi_w x 4
IYC, IPC = 0, 1


def _iyb(j):
    return 2 + 2 * j


def _ipb(j):
    return 3 + 2 * j


def _iyw(i):
    return 6 + i


def _ipw(i):
    return 10 + i


def _mck(veh: Vehicle):
    """Mass matrix, and the speed-independent stiffness and damping of the suspension."""
    M = np.diag([veh.m_c, veh.I_c, veh.m_b, veh.I_b, veh.m_b, veh.I_b] + [veh.m_w] * 4 +
                [veh.I_w] * 4)
    K = np.zeros((NQ, NQ))
    C = np.zeros((NQ, NQ))

    def add(mat, k, g):
        mat += k * np.outer(g, g)

    for j, lj in enumerate((veh.lc, -veh.lc)):
        # secondary lateral (2 per bogie) and yaw
        g = np.zeros(NQ)
        g[_iyb(j)], g[IYC], g[IPC] = 1.0, -1.0, -lj
        add(K, 2 * veh.k2y, g)
        add(C, 2 * veh.c2y, g)
        g = np.zeros(NQ)
        g[_ipb(j)], g[IPC] = 1.0, -1.0
        add(K, 2 * veh.k2x * veh.d2 ** 2, g)
        for w, aw in enumerate((veh.a, -veh.a)):
            i = 2 * j + w
            g = np.zeros(NQ)
            g[_iyw(i)], g[_iyb(j)], g[_ipb(j)] = 1.0, -1.0, -aw
            add(K, 2 * veh.k1y, g)
            g = np.zeros(NQ)
            g[_ipw(i)], g[_ipb(j)] = 1.0, -1.0
            add(K, 2 * veh.k1x * veh.d1 ** 2, g)
    return M, K, C


def wheelset_terms(veh: Vehicle, V: float, ct: Contact) -> tuple[np.ndarray, np.ndarray]:
    r"""The wheel-rail forces on one wheelset, q = [y, psi], as stiffness and damping
    (F = -K q - C q'): Kalker's linear creep with spin (F_y = -f22 xi_y - f23 phi,
    M_z = f23 xi_y - f33 phi per wheel; Kalker 1967), the creepages of the two wheels
    xi_x = -+(b psi'/V + lambda y / r0), xi_y = y'/V - psi, phi_L,R = psi'/V -+ eps_s y / r0,
    and the gravitational stiffness of the wheel loads' lateral components:

    .. math::

        F_y = -2 f_{22} (\dot y / V - \psi) - 2 f_{23} (\dot\psi / V - \varepsilon_s y / r_0)
              - W \varepsilon_g y

        M_z = -2 f_{11} b\,(b \dot\psi / V + \lambda y / r_0) + 2 f_{23} (\dot y / V - \psi)

    (Garg & Dukkipati, Dynamics of Railway Vehicle Systems 1984; Wickens,
    Fundamentals of Rail Vehicle Dynamics 2003).  Left out: f33 (Kalker's table as
    published in CONTACT has no C33; its moment is O((ab)/b^2) of the f11 b^2 term), the
    roll-rate creepage (Garg & Dukkipati's (1 + sigma)), the gravitational yaw stiffness
    W b delta0 psi (1e-4 of the primary yaw stiffness here) and the load transfer between
    the wheels (delta0 / (b eps_g), 2 % for the preset)."""
    f11, f22, f23 = ct.f11, ct.f22, ct.f23
    K = np.array([[ct.k_grav - 2 * f23 * ct.eps_s / veh.r0, -2 * f22],
                  [2 * f11 * veh.b * veh.conicity / veh.r0, 2 * f23]])
    C = np.array([[2 * f22 / V, 2 * f23 / V],
                  [-2 * f23 / V, 2 * f11 * veh.b ** 2 / V]])
    return K, C


def _creep(veh: Vehicle, V: float, ct: Contact):
    """The wheel-rail terms of the four wheelsets in the 14-DOF matrices."""
    K = np.zeros((NQ, NQ))
    C = np.zeros((NQ, NQ))
    Kw, Cw = wheelset_terms(veh, V, ct)
    for i in range(4):
        ix = [_iyw(i), _ipw(i)]
        K[np.ix_(ix, ix)] += Kw
        C[np.ix_(ix, ix)] += Cw
    return K, C


def _as_contact(veh: Vehicle, creep) -> Contact:
    if creep is None:
        return veh.contact()
    if isinstance(creep, Contact):
        return creep
    f11, f22 = creep[:2]   # (f11, f22[, f23]) given: the vehicle's geometry
    f23 = creep[2] if len(creep) > 2 else 0.0
    return replace(veh.contact(), f11=f11, f22=f22, f23=f23)


def system_matrix(veh: Vehicle, V: float, damper: YawDamper | None, c_eq: float | None = None,
                  creep: Contact | tuple | None = None,
                  k_eq: float | None = None) -> np.ndarray:
    r"""The first-order system x' = A x, x = [q, q', theta_1, theta_2] (theta: the Maxwell
    dampers' internal yaw states, present when the card has a series stiffness).  ``k_eq``:
    the series stiffness as linearised (free play), the card's k_s when None.

    Per bogie, with dpsi = psi_bogie - psi_body, k_r = n d_y^2 k_s, c_r = n d_y^2 c_eq and
    k_p,r = n d_y^2 k_par (the card's stiffness at the piston node: oil stiffness k_c of the
    equivalent-parameter model, gas spring), as the kernel has it:

    .. math:: T = k_r (\Delta\psi - \theta) = c_r \dot\theta + k_{p,r}\,\theta

    T the yaw moment on the frame (minus on the body).  A rigid card (no series spring) is
    T = c_r dpsi' + k_p,r dpsi: its parallel stiffness acts across the whole damper."""
    M, K, C = _mck(veh)
    Kc, Cc = _creep(veh, V, _as_contact(veh, creep))
    K = K + Kc
    C = C + Cc
    maxwell = damper is not None and damper.k_s is not None
    nth = 2 if maxwell else 0
    n = 2 * NQ + nth
    A = np.zeros((n, n))
    A[:NQ, NQ:2 * NQ] = np.eye(NQ)
    Minv = np.diag(1.0 / np.diag(M))
    if damper is not None:
        s = veh.n_dampers * veh.dy ** 2
        c_r = s * (damper.c0 if c_eq is None else c_eq)
        kp_r = s * damper.k_par
        for j in range(2):
            g = np.zeros(NQ)
            g[_ipb(j)], g[IPC] = 1.0, -1.0
            if maxwell:
                if c_r <= 0:
                    raise VehicleError(f"{damper.name}: the damper's linearised damping is "
                                       f"{c_r / s:.3g} N s/m; a Maxwell element needs it positive")
                k_r = s * (damper.k_s if k_eq is None else k_eq)
                K = K + k_r * np.outer(g, g)
                # generalized force +k_r theta g; c_r theta' = k_r (g.q - theta) - k_p,r theta
                A[NQ:2 * NQ, 2 * NQ + j] = Minv @ (k_r * g)
                A[2 * NQ + j, :NQ] = (k_r / c_r) * g
                A[2 * NQ + j, 2 * NQ + j] = -(k_r + kp_r) / c_r
            else:
                C = C + c_r * np.outer(g, g)
                K = K + kp_r * np.outer(g, g)
    A[NQ:2 * NQ, :NQ] = -Minv @ K
    A[NQ:2 * NQ, NQ:2 * NQ] = -Minv @ C
    return A


def _modes(A: np.ndarray):
    lam, vec = np.linalg.eig(A)
    osc = lam.imag > 1e-6
    return lam[osc], vec[:, osc]


def _least_damped(A: np.ndarray):
    lam, vec = _modes(A)
    i = int(np.argmax(lam.real))
    return lam[i], vec[:, i]


def mode_shares(veh: Vehicle, v: np.ndarray) -> dict:
    """Kinetic-energy shares of the carbody, the bogie frames and the wheelsets in a mode."""
    q = v[:NQ]
    M = np.diag(_mck(veh)[0])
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
    lam = v = prev = None
    for _ in range(60):
        A = system_matrix(veh, V, damper, c, creep, k)
        lams, vecs = _modes(A)
        i = int(np.argmin(np.abs(lams - target)))
        lam, v = lams[i], vecs[:, i]
        target = lam
        yw = np.abs(v[[_iyw(i) for i in range(4)]]).max()
        if yw == 0:
            break
        scale = amplitude / yw
        dpsi = v[[_ipb(0), _ipb(1)]] - v[IPC]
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
    """Refuse a wheelset amplitude [m] the linear contact cannot stand for: beyond the flange
    clearance the flange is in contact."""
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
    """The least damped oscillatory mode at speed V: (Re lambda, lambda, vector, c_eq).  A
    damper with free play carries nothing at small amplitude (none given): the vehicle's
    own mode."""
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
    """Sweep the speeds and bisect every crossing of the least damped mode: all the unstable
    speed ranges (``ranges``: from, to (None: still unstable at the sweep's end), the mode
    and frequency at its onset); ``critical_speed`` is the first onset."""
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
    return yaw_damper(damper.model, {**damper.values, **values}, damper.name)


def sensitivity(veh: Vehicle, damper: YawDamper, vc: float, params: list[str],
                amplitude: float | None = None, rel: float = 0.02,
                contact: Contact | None = None) -> dict:
    """Relative sensitivity (p / Vc) dVc/dp of the critical speed, central differences of
    +-2 % (+-1 % of the bracket around vc for the searches)."""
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
    """The critical speed against the vehicle-side assumptions (not the card's): for each of
    :data:`VEHICLE_ASSUMPTIONS` the relative sensitivity (p / Vc) dVc/dp (central
    differences of +-``rel``) and the critical speed at the two ends of a plausible range
    (None: stable up to three times vc)."""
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
    """Critical-speed band +-1 sigma over the card's standard errors (linear propagation with
    the card's correlations when it has them)."""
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


# ---------------------------------------------------------------------------------------------
# curving
# ---------------------------------------------------------------------------------------------
def curve_transition(veh: Vehicle, damper: YawDamper, radius: float, length: float,
                     speed: float, rate: float = 1000.0, hold: float | None = None) -> dict:
    """The damper driven through a transition into a curve (quasi-static kinematics): the
    relative yaw l / R ramps over L / V, then holds (``hold`` seconds, default as long as the
    transition); each damper's stroke is d_y psi(t), its force from the card's nonlinear
    kernel."""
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


def override(veh: Vehicle, conicity: float | None = None) -> Vehicle:
    return veh if conicity is None else replace(veh, conicity=conicity)


def wheelset_matrix(veh: Vehicle, V: float, k_y: float = 0.0, k_psi: float = 0.0,
                    contact: Contact | None = None) -> np.ndarray:
    """One wheelset on the track held by a lateral stiffness k_y [N/m] and a yaw stiffness
    k_psi [N m/rad] to a frame running straight at V: x = [y, psi, y', psi'], the wheel-rail
    terms of :func:`wheelset_terms` (the same the 14-DOF model uses)."""
    ct = contact or veh.contact()
    Kw, Cw = wheelset_terms(veh, V, ct)
    M = np.diag([veh.m_w, veh.I_w])
    K = Kw + np.diag([k_y, k_psi])
    A = np.zeros((4, 4))
    A[:2, 2:] = np.eye(2)
    A[2:, :2] = -np.linalg.solve(M, K)
    A[2:, 2:] = -np.linalg.solve(M, Cw)
    return A


def free_wheelset_matrix(veh: Vehicle, V: float) -> np.ndarray:
    """A single wheelset on the track, no suspension: x = [y, psi, y', psi'] (the kinematic
    oscillation of Klingel, wavelength 2 pi sqrt(b r0 / lambda), at low speed, where the
    creep forces, growing as 1/V, outweigh the gravitational stiffness)."""
    return wheelset_matrix(veh, V)


def klingel_wavelength(veh: Vehicle) -> float:
    return 2 * math.pi * math.sqrt(veh.b * veh.r0 / veh.conicity)
