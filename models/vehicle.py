r"""What a damper card means for the vehicle: linear lateral stability (hunting) and the yaw
damper's force through a curve transition.

**Model.**  A 4-axle vehicle on straight, rigid track: the carbody, two bogie frames and four
wheelsets, each in lateral displacement y and yaw psi (14 degrees of freedom; no roll).  Per
wheelset, linear Kalker creep without spin (V the speed, b the half distance of the rolling
circles, r0 the rolling radius, lambda the equivalent conicity):

.. math::

    F_y = -2 f_{11} (\dot y / V - \psi), \qquad
    M_z = -2 f_{22} b\,(b \dot\psi / V + \lambda y / r_0)

with :math:`f_{ii} = G c^2 C_{ii}`, :math:`c^2 = ab` of the Hertz contact from the wheel load
(Greenwood's equivalent radius of the rolling radius and the rail head radius).  Primary
suspension per wheelset: 2 k_1y laterally between the wheelset and the frame at the axle's
position (+-a), 2 k_1x d_1^2 in yaw; secondary per bogie: 2 k_2y and 2 c_2y laterally between
the frame and the carbody at +-l (half the bogie-centre distance), 2 k_2x d_2^2 in yaw.

**The yaw dampers enter with their own dynamics from the card.**  Per bogie, ``n`` dampers
at a lateral half-spacing d_y, stroke s = d_y (psi_bogie - psi_body).  A card with a series
stiffness k_s (k_t, k_c averaged) is a Maxwell element: in yaw, the torque
T = k_r (dpsi - theta) = c_r theta' with k_r = n d_y^2 k_s, c_r = n d_y^2 c_eq and theta an
internal state per bogie; a card without one is a dashpot, T = c_r dpsi'.  c_eq is the
card's law (with its dry friction) linearised: its slope at rest, or its describing function
at the hunting amplitude,

.. math:: c_{eq}(v_a) = \frac{1}{\pi v_a}\int_0^{2\pi} F_{law}(v_a \sin\theta)\sin\theta\,d\theta,

v_a the dashpot's velocity amplitude when the least damped mode is scaled to the given wheelset
amplitude (iterated to a fixed point).  **Free play** (the card's ``play``, half-width delta,
in series with k_s) is a dead zone: below it the damper carries no force, so at rest (small
amplitude) the vehicle runs as without yaw dampers; at an amplitude the spring-with-play enters
with its describing function, X the amplitude of the stroke across spring and play,

.. math:: k_{eq}(X) = k_s\left[1 - \frac{2}{\pi}\left(\arcsin\frac{\delta}{X}
          + \frac{\delta}{X}\sqrt{1 - \delta^2/X^2}\right)\right],\quad X > \delta,

and 0 for X <= delta (iterated with c_eq).  Valves are closed at hunting frequencies (the FSD
by-pass needs a half period longer than t_open; the position by-pass a stroke beyond x_h).

A stiffness in parallel with the whole damper (the card's gas spring k_gas) adds
n d_y^2 k_gas of yaw stiffness between bogie and carbody; the gas preload is static and does not
enter.

**Stability.**  The eigenvalues of the first-order system against speed; the critical speed is
where the least damped oscillatory mode's real part crosses zero (bisected), its frequency and
its shape (kinetic-energy shares: bogie hunting when the frames and wheelsets carry most of it,
body hunting when the carbody does); damping ratio zeta = -Re(lambda) / |lambda|.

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

from .params import ModelError

G_ACC = 9.80665


class VehicleError(ModelError):
    """A vehicle file or option that cannot be used."""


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
    c11: float = 4.12
    c22: float = 3.67
    f11: float | None = None   # given creep coefficients [N] (else from Hertz + Kalker)
    f22: float | None = None
    source: str = ""
    assumptions: dict = field(default_factory=dict)

    @property
    def wheel_load(self) -> float:
        """Static wheel load [N]: the whole vehicle over eight wheels."""
        return (self.m_c + 2 * self.m_b + 4 * self.m_w) * G_ACC / 8.0

    def creep(self) -> tuple[float, float, dict]:
        """(f11, f22) [N] and how they were obtained."""
        if self.f11 and self.f22:
            return self.f11, self.f22, {"given": True}
        N = self.wheel_load
        E = 2 * self.G * (1 + self.nu)
        E_star = E / (2 * (1 - self.nu ** 2))       # two steel bodies
        A = 1 / (2 * self.r0)                       # curvature sums: rolling direction
        B = 1 / (2 * self.rail_radius)              # lateral (coned wheel: rail head only)
        Re = 0.5 / math.sqrt(A * B)
        c = (3 * N * Re / (4 * E_star)) ** (1 / 3)
        f11 = self.G * c * c * self.c11
        f22 = self.G * c * c * self.c22
        return f11, f22, {"given": False, "wheel_load_n": N, "contact_radius_m": c,
                          "formula": "f_ii = G c^2 C_ii, c = (3 N R_e / 4 E*)^(1/3), "
                                     "R_e = 1 / (2 sqrt(A B)), A = 1/(2 r0), B = 1/(2 R_rail)"}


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
}
_OPTIONAL = {"rail_radius", "G", "nu", "c11", "c22", "f11", "f22"}
PRESETS = {"coach-003": "coach-003.toml"}


def load_vehicle(ref: str) -> Vehicle:
    """A preset name (``coach-003``) or a vehicle TOML file (units in the key names, as the
    preset in models/vehicles/ shows)."""
    import sys
    from pathlib import Path

    if sys.version_info >= (3, 11):
        import tomllib
    else:  # pragma: no cover
        import tomli as tomllib
    if ref in PRESETS:
        from importlib.resources import files

        text = files("models").joinpath("vehicles", PRESETS[ref]).read_text(encoding="utf-8")
        where = f"preset {ref}"
    else:
        p = Path(ref)
        if not p.is_file():
            raise VehicleError(f"{ref}: neither a vehicle preset ({', '.join(PRESETS)}) nor a "
                               "file")
        text = p.read_text(encoding="utf-8")
        where = str(p)
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise VehicleError(f"{where}: not valid TOML ({exc})") from None
    vals: dict = {}
    known = {s for s, _ in _KEYS} | {"assumptions"}
    for sec in doc:
        if isinstance(doc[sec], dict) and sec not in known:
            raise VehicleError(f"{where}: unknown section [{sec}]; sections: "
                               f"{', '.join(sorted(known))}")
    for (sec, key), name in _KEYS.items():
        if key in doc.get(sec, {}):
            v = doc[sec][key]
            if not isinstance(v, (int, float)) or isinstance(v, bool):
                raise VehicleError(f"{where}: [{sec}] {key} = {v!r}: expected a number")
            vals[name] = v
    for sec, table in doc.items():
        if isinstance(table, dict) and sec != "assumptions":
            for key in table:
                if (sec, key) not in _KEYS:
                    raise VehicleError(f"{where}: [{sec}] {key}: unknown key (units go in the "
                                       "name, e.g. mass_kg)")
    missing = [f"[{s}] {k}" for (s, k), n in _KEYS.items() if n not in vals and n not in _OPTIONAL]
    if missing:
        raise VehicleError(f"{where}: missing {', '.join(missing)}")
    vals["n_dampers"] = int(vals["n_dampers"])
    for n, v in vals.items():
        if n not in ("f11", "f22") and v <= 0 and n not in ("c2y", "k2x", "k2y"):
            raise VehicleError(f"{where}: {n} = {v}: must be positive")
    return Vehicle(name=str(doc.get("name", Path(ref).stem)), source=str(doc.get("source", "")),
                   assumptions=dict(doc.get("assumptions", {})), **vals)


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
    k_par: float = 0.0              # stiffness in parallel with the whole damper [N/m] (gas)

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
    from .compose import get_model
    from .simulation import quasi_static_force

    m = get_model(model)
    vals = {**m.defaults(), **(values or {})}
    spec = m.compile(vals)
    from . import kernel as K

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


def _creep(veh: Vehicle, V: float, f11: float, f22: float):
    """The wheel-rail terms as stiffness and damping (forces = -K q - C q')."""
    K = np.zeros((NQ, NQ))
    C = np.zeros((NQ, NQ))
    for i in range(4):
        y, p = _iyw(i), _ipw(i)
        C[y, y] += 2 * f11 / V
        K[y, p] -= 2 * f11
        C[p, p] += 2 * f22 * veh.b ** 2 / V
        K[p, y] += 2 * f22 * veh.b * veh.conicity / veh.r0
    return K, C


def system_matrix(veh: Vehicle, V: float, damper: YawDamper | None, c_eq: float | None = None,
                  creep: tuple[float, float] | None = None,
                  k_eq: float | None = None) -> np.ndarray:
    """The first-order system x' = A x, x = [q, q', theta_1, theta_2] (theta: the Maxwell
    dampers' internal yaw states, present when the card has a series stiffness).  ``k_eq``:
    the series stiffness as linearised (free play), the card's k_s when None."""
    M, K, C = _mck(veh)
    f11, f22 = creep or veh.creep()[:2]
    Kc, Cc = _creep(veh, V, f11, f22)
    K = K + Kc
    C = C + Cc
    maxwell = damper is not None and damper.k_s is not None
    nth = 2 if maxwell else 0
    n = 2 * NQ + nth
    A = np.zeros((n, n))
    A[:NQ, NQ:2 * NQ] = np.eye(NQ)
    Minv = np.diag(1.0 / np.diag(M))
    if damper is not None:
        c_r = veh.n_dampers * veh.dy ** 2 * (damper.c0 if c_eq is None else c_eq)
        for j in range(2):
            g = np.zeros(NQ)
            g[_ipb(j)], g[IPC] = 1.0, -1.0
            if damper.k_par:  # a gas spring acts across the whole damper, play or not
                K = K + veh.n_dampers * veh.dy ** 2 * damper.k_par * np.outer(g, g)
            if maxwell:
                k_r = veh.n_dampers * veh.dy ** 2 * (damper.k_s if k_eq is None else k_eq)
                K = K + k_r * np.outer(g, g)
                # generalized force +k_r theta g; theta' = (k_r / c_r)(g.q - theta)
                A[NQ:2 * NQ, 2 * NQ + j] = Minv @ (k_r * g)
                A[2 * NQ + j, :NQ] = (k_r / c_r) * g
                A[2 * NQ + j, 2 * NQ + j] = -k_r / c_r
            else:
                C = C + c_r * np.outer(g, g)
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


def _amplitude_ceq(veh, V, damper, amplitude, creep):
    """(c_eq, k_eq) at the hunting amplitude: the least damped mode scaled to the wheelset
    amplitude, the dashpot's velocity amplitude (and the stroke across the spring and its
    play) from it, iterated to a fixed point."""
    c = damper.c0
    k = damper.k_s
    for _ in range(60):
        A = system_matrix(veh, V, damper, c, creep, k)
        lam, v = _least_damped(A)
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
            break
        c = 0.5 * (c + c_new)
        k = None if k is None else 0.5 * (k + k_new)
    return c, k


def max_real(veh: Vehicle, V: float, damper: YawDamper | None, amplitude: float | None = None,
             creep=None) -> tuple[float, complex, np.ndarray, float | None]:
    """The least damped oscillatory mode at speed V: (Re lambda, lambda, vector, c_eq).  A
    damper with free play carries nothing at small amplitude (none given): the vehicle's
    own mode."""
    c, k = None, None
    if damper is not None and amplitude:
        c, k = _amplitude_ceq(veh, V, damper, amplitude, creep)
    elif damper is not None and damper.play > 0.0:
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


def stability(veh: Vehicle, damper: YawDamper | None, speeds: np.ndarray,
              amplitude: float | None = None) -> Stability:
    """Sweep the speeds, bisect the first crossing of the least damped mode."""
    creep = veh.creep()[:2]
    zeta, roots = [], []
    prev = None
    crit = None
    for V in speeds:
        re, lam, v, c = max_real(veh, float(V), damper, amplitude, creep)
        zeta.append([float(V), float(-lam.real / abs(lam))])
        roots.append([float(V), float(lam.real), float(lam.imag)])
        if prev is not None and crit is None and prev[1] < 0 <= re:
            lo, hi = prev[0], float(V)
            for _ in range(40):
                mid = 0.5 * (lo + hi)
                if max_real(veh, mid, damper, amplitude, creep)[0] < 0:
                    lo = mid
                else:
                    hi = mid
                if hi - lo < 1e-4:
                    break
            crit = 0.5 * (lo + hi)
        prev = (float(V), re)
    if crit is None and zeta and zeta[0][1] < 0:
        crit = float(speeds[0])  # unstable from the start
    if crit is None:
        return Stability(None, None, None, {}, zeta, roots, None)
    re, lam, v, c = max_real(veh, crit, damper, amplitude, creep)
    sh = mode_shares(veh, v)
    mode = "body hunting" if sh["carbody"] > 0.5 else "bogie hunting"
    k = None
    if damper is not None and damper.play > 0.0:
        k = _amplitude_ceq(veh, crit, damper, amplitude, creep)[1] if amplitude else 0.0
    return Stability(crit, float(lam.imag / (2 * np.pi)), mode, sh, zeta, roots,
                     c if c is not None else (damper.c0 if damper else None), k)


def with_values(damper: YawDamper, values: dict) -> YawDamper:
    return yaw_damper(damper.model, {**damper.values, **values}, damper.name)


def sensitivity(veh: Vehicle, damper: YawDamper, vc: float, params: list[str],
                amplitude: float | None = None, rel: float = 0.02) -> dict:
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
            vs.append(stability(veh, d2, speeds, amplitude).critical_speed)
        if len(vs) == 2 and None not in vs:
            out[name] = float((vs[0] - vs[1]) / (2 * rel * vc))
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
    from .simulation import simulate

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


def free_wheelset_matrix(veh: Vehicle, V: float) -> np.ndarray:
    """A single wheelset on the track, no suspension: x = [y, psi, y', psi'] (the kinematic
    oscillation of Klingel, wavelength 2 pi sqrt(b r0 / lambda), at low speed)."""
    f11, f22 = veh.creep()[:2]
    M = np.diag([veh.m_w, veh.I_w])
    C = np.diag([2 * f11 / V, 2 * f22 * veh.b ** 2 / V])
    K = np.array([[0.0, -2 * f11], [2 * f22 * veh.b * veh.conicity / veh.r0, 0.0]])
    A = np.zeros((4, 4))
    A[:2, 2:] = np.eye(2)
    A[2:, :2] = -np.linalg.solve(M, K)
    A[2:, 2:] = -np.linalg.solve(M, C)
    return A


def klingel_wavelength(veh: Vehicle) -> float:
    return 2 * math.pi * math.sqrt(veh.b * veh.r0 / veh.conicity)
