r"""Compiled simulation core (numba).

One kernel integrates every composed damper model.  The imposed displacement x(t) drives a
series spring s(delta) (stiffness k_t in tension, k_c in compression, free play p) connected to
the piston node x_d, which may carry a mass m.  At the piston node act, in parallel,

    f_v(v_d) = sigma(t) * law(v_d) + f_c g(v_d / v_eps)    (dashpot law + seal friction, g the
                                                          piecewise-linear sigmoid u/sqrt(1+u^2))
    f_p(x_d) = k_par x_d + f_par                                (gas spring / oil stiffness)

where sigma = thermal(T) * fsd(s_f) * pos(s_p) scales the dashpot law by the valve states and
the oil temperature.  The equations of motion are

    m dv_d/dt = s(x - x_d) - f_v(v_d) - f_p(x_d) =: G,      dx_d/dt = v_d,

and for m = 0 the algebraic constraint G = 0 (a stiff index-1 DAE, time constant c/k of
1-5 ms for a yaw damper).  The output force (tension positive) is the series-spring force
s(x - x_d), i.e. the force at the driven end.

Integration: three schemes, chosen by the compiled model (see :func:`advance`).

- Massless models with a series spring (maxwell, ifsd, pdyd, equivalent, ...): integrated
  *exactly*, with no step size set by the stiffness.  Over a sample interval the input is the
  causal quadratic through this sample and the last two (linear on the first step), so that a
  stiff damper sees the velocity at the sample rather than the interval's mean velocity half a
  sample earlier.  Every law reaches the kernel as a piecewise-linear table (curved laws finely
  tabulated by models.elements, the friction sigmoid interpolated at fixed points).  On one
  linear piece of the spring, s = k (d - delta), and of the dissipative force,
  f = a + b v_d, the constraint with d = x - x_d is the linear ODE
  b d' = A + B t + C t^2 - K d, solved in closed form (:func:`_exact_substep`: a quadratic
  particular solution plus exp(-K t / b)).  Where the solution leaves the piece (a law
  breakpoint, the free play, the tension/compression switch of the spring) the crossing time
  is located and the next piece taken, every piece the interval crosses
  (:func:`_exact_events`).  The cost therefore does not depend on b / K, which may be
  nanoseconds or seconds.  Without valves there is one sub-step per sample; valve states
  set a sub-step (models.simulation.internal_step: a tenth of tau_valve, tau_lag / 3, in
  time; models.simulation.internal_stroke: a 24th of the position by-pass's ramp width,
  in stroke, since its opening is a function of the piston position: a slow test is not cut
  into thousands of sub-steps over which the piston hardly moves).
- Models with an internal mass (maxwell_mass): every sample interval is split into
  ``ceil(dt / h_max)`` equal sub-steps with x interpolated linearly; each sub-step is the
  implicit trapezoidal rule, whose unknown, the piston velocity at the end of the sub-step,
  solves one scalar monotone equation R(v) = 0 (dR/dv > 0 for every admissible parameter set),
  found by Newton's method safeguarded by bisection (:func:`_solve`).  h_max resolves the
  mass-spring period (1/20 of 2 pi sqrt(m / k)) and the time constant c_min / k.
- Rigid models (no series spring: dashpot, bingham, bouc_wen): the piston follows x exactly
  and F = f_v(dx/dt) + f_p(x), with dx/dt from a second-order backward difference on the
  (possibly non-uniform) sample grid (causal, so the co-simulation step equals the batch run).
- Spencer's MR model (spencer, rigid): the internal point y (kept in the state's x_d) and z,
  w = x - y, w' = (c1 x' - alpha z - k0 w) / (c0 + c1), z' = phi(z, sign w') w', F = c1 y' =
  c1 (x' - w'); TR-BDF2 in time over sub-steps of at most SP_H, the rod speed the quadratic
  through the last three samples; each stage one bounded monotone equation in w
  (:func:`sp_stage`), so the cost does not depend on how stiff the pre-yield branch is.

Valve and thermal states are held over a sub-step (they evolve on time scales of 10 ms to
minutes): predicted at its start, corrected at its end, and the sub-step solved once more with
the corrected openings when they changed (:func:`_valves_predicted`, :func:`_valves_corrected`).
The FSD valve's sub-step is taken only while the valve moves: an interval with the opening
within FSD_SETTLED of its target and no reservoir running empty is one piece (P_HSET), one in
which the piston reverses is solved again on the valve's sub-steps (massless models):
- FSD by-pass: the reservoir fraction emptied q grows at 1/t_open from the moment the piston
  velocity changes sign, and is reset to 0 at the next change of sign (it refills at once): a
  stroke whose speed has passed v_reverse reverses when its speed reaches zero, one that has
  not yet when its speed crosses zero (_fsd_direction: the arming keeps noise around v = 0,
  and a piston standing in a free play, from counting as reversals); the valve
  opening s_f relaxes with time constant tau_valve towards 1 when q >= 1, towards 0 otherwise.
  The law is scaled by 1 - s_f (1 - r_f).
- position by-pass: s_p = smoothstep(|x_d|) around x_h (laws.position_valve_opening), evaluated
  implicitly (predicted, then corrected once); the law is scaled by 1 - s_p (1 - r_p).
- valve lag: the main valve reaches the opening its pressure asks for with a time constant
  tau_lag.  The dashpot force is sc * c * v_d with c the valve's coefficient, relaxing as
  tau_lag c' = c_F(c v_d) - c, where c_F(F) = F / law^-1(F) is the law's secant coefficient at
  the force F (the valve responds to the pressure, not to the speed).  Exact relaxation for a
  target moving linearly over the sub-step (predicted at its start, corrected once at its
  end); the sub-step uses the coefficient's mean.  A linear law has a constant secant: no lag.
  Needs a series spring (the pressure lives in the compressible oil).
- temperature: either an input channel (interpolated) or a lumped thermal mass
  C dT/dt = f_v v_d - G_th (T - T_amb).
- Bouc-Wen hysteresis (rigid models only): the force gains alpha k x + (1 - alpha) k z, with
  z' = A x' - beta |x'| |z|^(n-1) z - gamma x' |z|^n.  z' is proportional to x': z is a function
  of the path of x, dz/dx = phi_s(z) = A - (beta s sign(z) + gamma) |z|^n with s the sign of the
  motion.  Over each of BW_SUBSTEPS equal parts of a sample's travel it is advanced by TR-BDF2
  in x (L-stable, second order: a trapezoidal stage to 2 - sqrt 2 of the part, then BDF2);
  each stage solves z - a - b phi_s(z) = 0, whose slope is >= 1 when beta >= |gamma|, so a
  safeguarded Newton finds its one root whatever A, beta and gamma (the cost does not depend on
  how stiff the pre-yield branch is).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from dampfit.models.laws import FRICTION_G, FRICTION_U

from dampfit.models.layout import (  # noqa: F401  (the layout is part of the kernel's interface)
    LAW_POWER, LAW_PWL, LAW_SMOOTH, NP, NREC, NS, P_CTH, P_FC, P_FPAR, P_FSD, P_FSDR, P_GTH,
    P_DXINV, P_HINV, P_HSET, P_KAPPA, P_KC, P_KPAR, P_KT, P_LAW, P_MASS, P_PLAY, P_POS, P_POSR,
    P_RIGID, P_TAMB,
    P_FCC, P_FRAMP, P_TAUL, P_THM, P_TAUV, P_TOPEN, P_TREF, P_VEPS, P_VREV, P_XH, P_XW, REC_Q,
    REC_SF, REC_SP, REC_T,
    REC_VD, REC_XD, S_DIR, S_DV, S_EE, S_EL, S_F, S_G, S_N, S_Q, S_SF, S_SP, S_T, S_TEMP,
    S_TIN, S_TPREV, S_VD, S_X, S_XD, S_XPREV, S_CL, S_Z, S_U, S_UIN, REC_Z, REC_U, P_BW, P_BWK, P_BWAL, P_BWA,
    P_BWB, P_BWG, P_BWN, P_SP, P_SPAL, P_SPC0, P_SPK0, P_SPC1, P_SPA, P_SPG, P_SPBR, P_SPN,
    P_SPALB, P_SPC0B, P_SPC1B, P_SPETA, P_LG, P_LGS0, P_LGFC, P_LGFS, P_LGVS, P_LGB, S_LGE,
    S_LGC, P_LGAS, P_LGFCC, P_LGFSC)


def dependency_key() -> str:
    """A digest of what the compiled code takes from other modules as constants: the friction
    table (``laws.FRICTION_U``, ``FRICTION_G``) and every index of ``models.layout``."""
    import hashlib

    from dampfit.models import layout

    h = hashlib.sha256(repr(FRICTION_U.tolist()).encode())  # G is U / sqrt(1 + U^2), IEEE
    for name in sorted(vars(layout)):
        if name.isupper():
            h.update(f"{name}={getattr(layout, name)!r};".encode())
    return h.hexdigest()[:16]


# numba's disk cache is keyed on this file's text alone, yet the compiled code holds the
# friction table and the layout's indices as constants: a change there, with this file as it
# was, would load the code compiled for the old ones (a checkout, or an upgrade that leaves
# __pycache__ behind).  This key is part of the text: change it with them.
DEPENDENCY_KEY = "1f562b577bcf5db0"
if dependency_key() != DEPENDENCY_KEY:  # a developer's slip, caught before any compiled code
    raise ImportError(
        f"dampfit.models.kernel: DEPENDENCY_KEY is {DEPENDENCY_KEY!r} but the friction table "
        f"and the layout give {dependency_key()!r}: set it to that (numba's cache would "
        "otherwise load code compiled for the old constants)")


@njit(cache=True, error_model="numpy")
def law_pwl(v, lp):
    """Piecewise-linear dashpot law: force, slope, and the velocity interval on which this
    linear piece is exact (every law returns one; a curved law returns the point v).  lp:
    [n, v_1..v_n, f_1..f_n, slope_below, slope_above, slope_1..slope_{n-1}] (1-based positions
    in lp; slope_i is the slope between v_i and v_{i+1}, stored to avoid a division)."""
    n = int(lp[0])
    if v <= lp[1]:
        s = lp[1 + 2 * n]
        return lp[1 + n] + s * (v - lp[1]), s, -np.inf, lp[1]
    if v >= lp[n]:
        s = lp[2 + 2 * n]
        return lp[2 * n] + s * (v - lp[n]), s, lp[n], np.inf
    lo = 1
    hi = n
    while hi - lo > 1:
        mid = (lo + hi) >> 1
        if lp[mid] <= v:
            lo = mid
        else:
            hi = mid
    s = lp[2 * n + 2 + lo]
    return lp[lo + n] + s * (v - lp[lo]), s, lp[lo], lp[hi]


# every law reaches the kernel as a piecewise-linear table (curved laws finely tabulated by
# models.elements); one law function keeps the kernel free of function arguments, so that
# numba's on-disk cache works and no curved-law code sits in the hot path
LAW_FUNCTIONS = {LAW_PWL: law_pwl, LAW_POWER: law_pwl, LAW_SMOOTH: law_pwl}


@njit(cache=True, error_model="numpy")
def law_pwl_forces(v, lp):
    """:func:`law_pwl`'s force at every velocity of the array ``v`` (one call, not one per
    point from Python)."""
    out = np.empty(v.shape[0])
    for i in range(v.shape[0]):
        out[i] = law_pwl(v[i], lp)[0]
    return out


LAW_FORCES = {LAW_PWL: law_pwl_forces, LAW_POWER: law_pwl_forces, LAW_SMOOTH: law_pwl_forces}


# the piece walks (inversion of the law, events within a sub-step) cross every piece between
# two states: a finely tabulated law (power law: 2000 points a side) may be crossed from end to
# end in one coarse sample step.  A safety bound only, never reached by a monotone law.
MAX_PIECES = 1 << 22
# events of zero duration in a row after which the state is taken to be held on a boundary
STALL_EVENTS = 16

_FU = FRICTION_U
_FG = FRICTION_G
_FS = np.diff(FRICTION_G) / np.diff(FRICTION_U)
_NF = len(FRICTION_U)


@njit(cache=True, error_model="numpy")
def friction_piece(v, dirn, fc, fcc, veps, ramp):
    """Dry friction f_c g(v / v_eps) for v > 0 and fcc g(v / v_eps) for v < 0 (rebound and
    compression levels), g the piecewise-linear sigmoid of :func:`dampfit.models.laws.coulomb_friction`:
    force, slope and the velocity interval of the linear piece at v (at a breakpoint the piece
    on the side ``dirn`` points to).  With ``ramp`` > 0 g is the saturation min(|u|, 1) sign u
    instead: the friction rises linearly up to v_eps and stays at its level beyond."""
    if fc == 0.0 and fcc == 0.0:
        return 0.0, 0.0, -np.inf, np.inf
    # the pieces are located in velocity (w against U_j v_eps, the same products that bound
    # them), so that a velocity returned as a piece's end finds the next piece whatever v_eps
    sg = 1.0
    w = v
    dn = dirn
    if w < 0.0 or (w == 0.0 and dirn < 0):
        sg = -1.0
        w = -w
        dn = -dirn
    if ramp > 0.0:
        if w < veps or (w == veps and dn < 0):
            f, sl, lo, hi = w / veps, 1.0, 0.0, veps
        else:
            f, sl, lo, hi = 1.0, 0.0, veps, np.inf
        if sg > 0.0:
            return fc * f, fc / veps * sl, lo, hi
        return -fcc * f, fcc / veps * sl, -hi, -lo
    top = _FU[_NF - 1] * veps
    # piece j: [U_j, U_{j+1}] v_eps; the upper convention at a breakpoint unless dn < 0
    if w >= top and not (w == top and dn < 0):
        f, sl, lo, hi = _FG[_NF - 1], 0.0, top, np.inf
    else:
        lo_i = 0
        hi_i = _NF - 1
        while hi_i - lo_i > 1:
            mid = (lo_i + hi_i) >> 1
            um = _FU[mid] * veps
            if um < w or (um == w and dn >= 0):
                lo_i = mid
            else:
                hi_i = mid
        sl = _FS[lo_i]
        lo = _FU[lo_i] * veps
        hi = _FU[hi_i] * veps
        f = _FG[lo_i] + sl * (w - lo) / veps
    if sg > 0.0:
        return fc * f, fc / veps * sl, lo, hi
    return -fcc * f, fcc / veps * sl, -hi, -lo


@njit(cache=True, error_model="numpy")
def friction_eval(v, fc, fcc, veps, ramp):
    """Dry friction force and slope at v (see :func:`friction_piece`)."""
    f, s, _lo, _hi = friction_piece(v, 1, fc, fcc, veps, ramp)
    return f, s


@njit(cache=True, error_model="numpy", inline="always")
def law_piece(v, dirn, lp):
    """The dashpot law's linear piece at v: force, slope, velocity interval (at a breakpoint,
    the piece on the side ``dirn`` points to)."""
    n = int(lp[0])
    if v < lp[1] or (v == lp[1] and dirn < 0):
        s = lp[1 + 2 * n]
        return lp[1 + n] + s * (v - lp[1]), s, -np.inf, lp[1]
    if v > lp[n] or (v == lp[n] and dirn >= 0):
        s = lp[2 + 2 * n]
        return lp[2 * n] + s * (v - lp[n]), s, lp[n], np.inf
    lo = 1
    hi = n
    while hi - lo > 1:
        mid = (lo + hi) >> 1
        if lp[mid] < v or (lp[mid] == v and dirn >= 0):
            lo = mid
        else:
            hi = mid
    s = lp[2 * n + 2 + lo]
    return lp[lo + n] + s * (v - lp[lo]), s, lp[lo], lp[hi]


@njit(cache=True, error_model="numpy")
def spring_eval(d, kt, kc, play):
    """Series spring force and slope at deflection d (tension positive)."""
    if d > play:
        return kt * (d - play), kt
    if d < -play:
        return kc * (d + play), kc
    return 0.0, 0.0


@njit(cache=True, error_model="numpy")
def pos_opening(xd, xh, xw):
    """Opening of the position by-pass at piston displacement xd (0 closed .. 1 open).

    A smoothstep u^2 (3 - 2u) of u = (|xd| - xh) / xw + 1/2: closed for |xd| <= xh - xw/2,
    open for |xd| >= xh + xw/2.

    Parameters
    ----------
    xd : float
        Piston displacement from mid-stroke [m].
    xh : float
        Cutting position x_h [m].
    xw : float
        Port width [m].

    Returns
    -------
    float
        The opening s_p [-].
    """
    u = (abs(xd) - xh) / xw + 0.5
    if u <= 0.0:
        return 0.0
    if u >= 1.0:
        return 1.0
    return u * u * (3.0 - 2.0 * u)


@njit(cache=True, error_model="numpy")
def _rd(v, m, h, hh, v0, g0, xd0, xa, p, lp, scale):
    """Residual R(v), its slope dR/dv, the net piston force G, the dissipative force f_v, their
    slopes, and the velocity interval [vlo, vhi] on which R is exactly linear (the same law
    piece and spring piece, no friction): a Newton step that stays inside it is exact.
    hh = 2 / h (passed in to keep divisions out of the inner loop)."""
    c0 = xa - xd0 - 0.5 * h * v0
    dlt = c0 - 0.5 * h * v
    play = p[P_PLAY]
    if dlt > play:
        s = p[P_KT] * (dlt - play)
        ds = p[P_KT]
        slo = -np.inf
        shi = hh * (c0 - play)
    elif dlt < -play:
        s = p[P_KC] * (dlt + play)
        ds = p[P_KC]
        slo = hh * (c0 + play)
        shi = np.inf
    else:
        s = 0.0
        ds = 0.0
        slo = hh * (c0 - play)
        shi = hh * (c0 + play)
    fl, dl, llo, lhi = law_pwl(v, lp)
    ff, dff, flo, fhi = friction_piece(v, 1, p[P_FC], p[P_FCC], p[P_VEPS], p[P_FRAMP])
    if flo > llo:
        llo = flo
    if fhi < lhi:
        lhi = fhi
    xd = xd0 + 0.5 * h * (v0 + v)
    fv = scale * fl + ff
    dfv = scale * dl + dff
    g = s - fv - p[P_KPAR] * xd - p[P_FPAR]
    dg = -0.5 * h * ds - dfv - 0.5 * h * p[P_KPAR]
    vlo = llo if llo > slo else slo
    vhi = lhi if lhi < shi else shi
    if m > 0.0:
        return m * (v - v0) - 0.5 * h * (g0 + g), m - 0.5 * h * dg, g, fv, dg, dfv, vlo, vhi
    return -g, -dg, g, fv, dg, dfv, vlo, vhi


@njit(cache=True, error_model="numpy")
def _solve(vguess, m, h, v0, g0, xd0, xa, p, lp, scale):
    """Safeguarded Newton for the monotone scalar equation R(v) = 0.

    A Newton step that stays on the same linear piece of R is exact and ends the solve (the
    usual case for piecewise-linear laws: one residual evaluation per sub-step).  Otherwise it
    iterates until |R| < 1e-9 N (1e-9 h N s with a mass) or the step reaches round-off, with
    bisection whenever Newton leaves the bracket."""
    rtol = 1e-9 if m == 0.0 else 1e-9 * h
    hh = 2.0 / h
    v = vguess
    lo = -np.inf
    hi = np.inf
    for _ in range(200):
        r, d, g, fv, dg, dfv, vlo, vhi = _rd(v, m, h, hh, v0, g0, xd0, xa, p, lp, scale)
        if abs(r) <= rtol:
            return v, g, fv
        vn = v - r / d
        if vlo <= vn <= vhi:
            return vn, g + dg * (vn - v), fv + dfv * (vn - v)
        if r > 0.0:
            if v < hi:
                hi = v
        else:
            if v > lo:
                lo = v
        if abs(vn - v) <= 1e-15 + 1e-13 * abs(v):
            r, d, g, fv, dg, dfv, vlo, vhi = _rd(vn, m, h, hh, v0, g0, xd0, xa, p, lp, scale)
            return vn, g, fv
        if (vn <= lo or vn >= hi) and lo > -np.inf and hi < np.inf:
            vn = 0.5 * (lo + hi)  # Newton left the bracket: bisect
        v = vn
    return v, g, fv


# ---- exact integration of the massless Maxwell-type models -------------------------------
@njit(cache=True, error_model="numpy", inline="always")
def _fv_piece(v, dirn, sc, p, lp):
    """Total dissipative force sc * law(v) + friction(v) on its linear piece at v: intercept a,
    slope b (f = a + b v) and the velocity interval of the piece."""
    fl, sl, lo, hi = law_piece(v, dirn, lp)
    ff, sf, flo, fhi = friction_piece(v, dirn, p[P_FC], p[P_FCC], p[P_VEPS], p[P_FRAMP])
    if flo > lo:
        lo = flo
    if fhi < hi:
        hi = fhi
    b = sc * sl + sf
    return sc * fl + ff - b * v, b, lo, hi


@njit(cache=True, error_model="numpy")
def _invert(F, v, sc, p, lp):
    """The piston velocity at which the dissipative force equals F (the law is monotone and
    piecewise linear: walk from v piece by piece; exact on the piece that holds it).  Returns
    v and that piece (a, b, lo, hi)."""
    a, b, lo, hi = _fv_piece(v, 1, sc, p, lp)
    for _ in range(MAX_PIECES):
        f = a + b * v
        if f < F:
            if b > 0.0:
                vn = (F - a) / b
                if vn <= hi:
                    return vn, a, b, lo, hi
            if hi == np.inf:
                return v, a, b, lo, hi
            v = hi
            a, b, lo, hi = _fv_piece(v, 1, sc, p, lp)
        elif f > F:
            if v == lo:
                a, b, lo, hi = _fv_piece(v, -1, sc, p, lp)
                if a + b * v <= F:
                    return v, a, b, lo, hi
            if b > 0.0:
                vn = (F - a) / b
                if vn >= lo:
                    return vn, a, b, lo, hi
            if lo == -np.inf:
                return v, a, b, lo, hi
            v = lo
            a, b, lo, hi = _fv_piece(v, -1, sc, p, lp)
        else:
            return v, a, b, lo, hi
    return v, a, b, lo, hi


@njit(cache=True, error_model="numpy", inline="always")
def _spring_piece(d, dird, p):
    """Series spring piece at deflection d: stiffness k, offset delta (s = k (d - delta)) and
    the deflection interval of the piece (at a boundary, the side ``dird`` points to)."""
    kt = p[P_KT]
    kc = p[P_KC]
    play = p[P_PLAY]
    if kt == kc and play == 0.0:
        return kt, 0.0, -np.inf, np.inf
    if d > play or (d == play and dird > 0):
        return kt, play, play, np.inf
    if d < -play or (d == -play and dird < 0):
        return kc, -play, -np.inf, -play
    return 0.0, 0.0, -play, play


@njit(cache=True, error_model="numpy")
def _closed(t, A, B, C, K, b, d0):
    """Deflection d(t) and its rate of  b d' = A + B t + C t^2 - K d  from d(0) = d0 (exact)."""
    if b > 0.0 and K > 0.0:
        iK = 1.0 / K
        lam = K / b
        P2 = C * iK
        P1 = (B - 2.0 * b * P2) * iK
        P0 = (A - b * P1) * iK
        e = (d0 - P0) * math.exp(-lam * t)
        return P0 + (P1 + P2 * t) * t + e, P1 + 2.0 * P2 * t - lam * e
    if b > 0.0:
        return d0 + (A + (0.5 * B + C * t / 3.0) * t) * t / b, (A + (B + C * t) * t) / b
    if K > 0.0:
        return (A + (B + C * t) * t) / K, (B + 2.0 * C * t) / K
    return d0, 0.0


# not inlined into advance() at numba's level (it was, at both call sites): the kernel's first
# compilation took 29 s instead of 36 s on this account, the force is the same to the bit and
# an evaluation costs the same within this machine's noise (a few %)
@njit(cache=True, error_model="numpy")
def _exact_substep(h, xs, u0, u1, d, v, sc, p, lp, inv, ih, ek, ee, el):
    r"""Advance the massless model exactly over h with x = xs + u0 t + u1 t^2 / 2.

    On one linear piece of the spring, s = k (d - delta), and of the dissipative law,
    f = a + b v_d, the constraint s(d) = f(v_d) + k_par x_d + f_par with v_d = x' - d' and
    x_d = x - d is the linear ODE  b d' = A + B t + C t^2 - K d  (A = a + b u0 + k_par xs +
    f_par + k delta, B = b u1 + k_par u0, C = k_par u1 / 2, K = k + k_par), solved in closed
    form (a quadratic particular solution plus exp(-K t / b)).  Where the solution leaves the
    piece — v_d past a breakpoint of the law, d past a spring boundary (free play,
    tension/compression) — the crossing is located (v_d and d are each the sum of a quadratic
    or linear term and one exponential: at most one extremum each) and the next piece taken.
    The cost does not depend on how stiff the damper is (b / K may be nanoseconds or
    seconds).  Returns the deflection, the piston velocity, the dissipative force at the end,
    and the cache (key, exp(-K h / b), K / b) of the law piece.

    The arguments (short: numba compiles every name into the hot loop):

    ========  =================================================================
    h         the sub-step [s]
    xs        the rod's displacement at its start [m]
    u0, u1    the rod's speed at its start [m/s] and its rate [m/s^2]
    d         the spring's deflection x - x_d at its start [m]
    v         the piston's speed at its start [m/s]
    sc        the law's scale (valves, temperature) [-]
    p, lp     the parameter tuple, the law table
    inv       the scale changed since v was found: find it again from d
    ih        1 / h
    ek        the cache's key of the last sub-step, b / h of its law piece (state S_G)
    ee, el    ... and its exp(-K h / b) and K / b (state S_EE, S_EL), used again while the
              piece's b / h is the same
    ========  ================================================================="""
    kpar = p[P_KPAR]
    fpar = p[P_FPAR]
    k, dl, dlo, dhi = _spring_piece(d, 1 if u0 - v >= 0.0 else -1, p)
    if inv:
        # the law's scale changed since v was computed (valves, temperature): the velocity
        # at which the dissipative force balances the spring
        Fd = k * (d - dl) - kpar * (xs - d) - fpar
        v, a, b, vlo, vhi = _invert(Fd, v, sc, p, lp)
        dirv = 1 if k * (u0 - v) - kpar * v >= 0.0 else -1
        if (v == vlo and dirv < 0) or (v == vhi and dirv > 0):
            a, b, vlo, vhi = _fv_piece(v, dirv, sc, p, lp)
    else:
        # the same law as at the end of the last step: v is consistent with d already
        dirv = 1 if k * (u0 - v) - kpar * v >= 0.0 else -1
        a, b, vlo, vhi = _fv_piece(v, dirv, sc, p, lp)
    dird = 1 if u0 - v >= 0.0 else -1
    if (d == dlo and dird < 0) or (d == dhi and dird > 0):
        k, dl, dlo, dhi = _spring_piece(d, dird, p)
    K = k + kpar
    if dlo == -np.inf and dhi == np.inf and b > 0.0 and K > 0.0:
        # the usual case: one spring piece and no law breakpoint crossed.  exp(-K h / b) and
        # K / b are kept from the last step while the piece and h stay the same (they sit on
        # the chain of dependent operations from one sample to the next)
        key = b * ih
        if key == ek:
            e = ee
            lam = el
        else:
            lam = K / b
            e = math.exp(-lam * h)
        iK = 1.0 / K
        A = a + b * u0 + kpar * xs + fpar + k * dl
        B = b * u1 + kpar * u0
        P2 = 0.5 * kpar * u1 * iK
        P1 = (B - 2.0 * b * P2) * iK
        P0 = (A - b * P1) * iK
        g0 = lam * (d - P0)          # v_d(t) = al + be t + g0 exp(-lam t)
        al = u0 - P1
        be = u1 - 2.0 * P2
        ge = g0 * e
        v1 = al + be * h + ge
        # v_d over the step lies within its linear part's range widened by the exponential's
        lin1 = al + be * h
        wlo = (al if al < lin1 else lin1) + (ge if ge < g0 else g0)
        whi = (al if al > lin1 else lin1) + (ge if ge > g0 else g0)
        if vlo <= wlo and whi <= vhi:
            d1 = P0 + (P1 + P2 * h) * h + (d - P0) * e
            return d1, v1, a + b * v1, key, e, lam
    d, v, fv = _exact_events(h, xs, u0, u1, d, v, sc, p, lp, k, dl, dlo, dhi, a, b, vlo, vhi,
                             dirv, dird)
    return d, v, fv, 0.0, 0.0, 0.0


@njit(cache=True, error_model="numpy")
def _range(tend, A, B, C, K, b, d0, u0, u1, which):
    """Bounds of d(t) (which = 0) or v_d(t) (which = 1) over [0, tend]: the polynomial part
    at its ends and vertex, plus the range of the exponential part (conservative, cheap)."""
    e_lo = 0.0
    e_hi = 0.0
    if b > 0.0 and K > 0.0:
        iK = 1.0 / K
        lam = K / b
        P2 = C * iK
        P1 = (B - 2.0 * b * P2) * iK
        P0 = (A - b * P1) * iK
        if which == 0:
            c0, c1, c2 = P0, P1, P2
            g = d0 - P0
        else:
            c0, c1, c2 = u0 - P1, u1 - 2.0 * P2, 0.0
            g = lam * (d0 - P0)
        ge = g * math.exp(-lam * tend)
        e_lo = g if g < ge else ge
        e_hi = g if g > ge else ge
    elif b > 0.0:
        if which == 0:
            c0, c1, c2 = d0, A / b, 0.5 * B / b
        else:
            c0, c1, c2 = u0 - A / b, u1 - B / b, 0.0
    elif K > 0.0:
        if which == 0:
            c0, c1, c2 = A / K, B / K, C / K
        else:
            c0, c1, c2 = u0 - B / K, u1 - 2.0 * C / K, 0.0
    else:
        if which == 0:
            c0, c1, c2 = d0, 0.0, 0.0
        else:
            c0, c1, c2 = u0, u1, 0.0
    y0 = c0
    y1 = c0 + (c1 + c2 * tend) * tend
    lo = y0 if y0 < y1 else y1
    hi = y0 if y0 > y1 else y1
    if c2 != 0.0:
        tv = -c1 / (2.0 * c2)
        if 0.0 < tv < tend:
            yv = c0 + (c1 + c2 * tv) * tv
            if yv < lo:
                lo = yv
            if yv > hi:
                hi = yv
    return lo + e_lo, hi + e_hi


@njit(cache=True, error_model="numpy")
def _val(t, A, B, C, K, b, d0, u0, u1, which):
    dd, ddd = _closed(t, A, B, C, K, b, d0)
    return dd if which == 0 else u0 + u1 * t - ddd


@njit(cache=True, error_model="numpy")
def _exit_time(tend, A, B, C, K, b, d0, u0, u1, lo, hi, which):
    """First time in (0, tend] at which d(t) (which = 0) or v_d(t) (which = 1) leaves
    [lo, hi], or inf.  Each is a polynomial (degree <= 2) plus one exponential: when their
    range (:func:`_range`) stays inside, nothing is crossed; otherwise the crossing is
    bracketed (the end, or a point found between) and located by regula falsi (Illinois)."""
    rlo, rhi = _range(tend, A, B, C, K, b, d0, u0, u1, which)
    y0 = _val(0.0, A, B, C, K, b, d0, u0, u1, which)
    ye = _val(tend, A, B, C, K, b, d0, u0, u1, which)
    # a crossing must exceed the round-off of the closed form (which starts exactly on a
    # boundary after an event: a spurious exit there would chatter between two pieces)
    tol = 1e-12 * (abs(y0) + abs(ye) + (abs(lo) if lo > -np.inf else 0.0)
                   + (abs(hi) if hi < np.inf else 0.0)) + 1e-300
    lo -= tol
    hi += tol
    if lo <= rlo and rhi <= hi:
        return np.inf
    tout = tend
    if lo <= ye <= hi:
        # out and back within the interval: look for a point outside (the exponential's time
        # scale b / K may be far shorter than tend: geometric from it, then uniform)
        tout = -1.0
        if b > 0.0 and K > 0.0:
            tt = 1e-3 * b / K
            while tt < tend:
                y = _val(tt, A, B, C, K, b, d0, u0, u1, which)
                if y < lo or y > hi:
                    tout = tt
                    break
                tt *= 2.0
        if tout < 0.0:
            for j in range(1, 32):
                tt = tend * j / 32.0
                y = _val(tt, A, B, C, K, b, d0, u0, u1, which)
                if y < lo or y > hi:
                    tout = tt
                    break
        if tout < 0.0:
            return np.inf
    yo = _val(tout, A, B, C, K, b, d0, u0, u1, which)
    bound = hi - tol if yo > hi else lo + tol
    t_in = 0.0
    f_in = y0 - bound
    t_out = tout
    f_out = yo - bound
    side = 0
    for _i in range(100):
        if t_out - t_in <= 1e-15 * (1.0 + t_out):
            break
        if f_out != f_in:
            tm = t_out - f_out * (t_out - t_in) / (f_out - f_in)
        else:
            tm = 0.5 * (t_in + t_out)
        if not (t_in < tm < t_out):
            tm = 0.5 * (t_in + t_out)
        fm = _val(tm, A, B, C, K, b, d0, u0, u1, which) - bound
        outside = fm > 0.0 if yo > hi else fm < 0.0
        if outside:
            t_out, f_out = tm, fm
            if side == -1:
                f_in *= 0.5
            side = -1
        else:
            t_in, f_in = tm, fm
            if side == 1:
                f_out *= 0.5
            side = 1
        if fm == 0.0:
            return tm
    return t_out


@njit(cache=True, error_model="numpy")
def _exact_events(h, xs, u0, u1, d, v, sc, p, lp, k, dl, dlo, dhi, a, b, vlo, vhi, dirv, dird):
    """:func:`_exact_substep` across breakpoints: event by event, each located."""
    kpar = p[P_KPAR]
    fpar = p[P_FPAR]
    x = xs
    tl = h
    stall = 0
    for _ in range(MAX_PIECES):
        K = k + kpar
        A = a + b * u0 + kpar * x + fpar + k * dl
        B = b * u1 + kpar * u0
        C = 0.5 * kpar * u1
        tv = _exit_time(tl, A, B, C, K, b, d, u0, u1, vlo, vhi, 1)
        td = np.inf
        if dlo > -np.inf or dhi < np.inf:
            td = _exit_time(tl if tv == np.inf else tv, A, B, C, K, b, d, u0, u1, dlo, dhi, 0)
        if tv == np.inf and td == np.inf:
            d1, dd1 = _closed(tl, A, B, C, K, b, d)
            d = d1
            v = u0 + u1 * tl - dd1
            break
        te = td if td <= tv else tv
        stall = stall + 1 if te <= 1e-12 * h else 0
        if stall > STALL_EVENTS:
            # the state sits on a boundary that both sides push it back onto (the edge of
            # the free play at a reversal, where the force is zero on both sides): the rest
            # of the step on this piece, without further events
            d1, dd1 = _closed(tl, A, B, C, K, b, d)
            d = d1
            v = u0 + u1 * tl - dd1
            break
        dn, ddn = _closed(te, A, B, C, K, b, d)
        vn = u0 + u1 * te - ddn
        # the bisection ends just outside the piece: the side crossed is the one passed
        if td <= tv:
            db = dhi if dn >= dhi else dlo
            dird = 1 if db == dhi else -1
            d = db
            k, dl, dlo, dhi = _spring_piece(d, dird, p)
            v = vn
            if td == tv:
                v = vhi if vn >= vhi else vlo
                dirv = 1 if v == vhi else -1
        else:
            d = dn
            v = vhi if vn >= vhi else vlo
            dirv = 1 if v == vhi else -1
        x += (u0 + 0.5 * u1 * te) * te
        u0 += u1 * te
        tl -= te
        a, b, vlo, vhi = _fv_piece(v, dirv, sc, p, lp)
        if tl <= 0.0:
            break
    return d, v, a + b * v


@njit(cache=True, error_model="numpy")
def ptuple(p):
    """Parameter vector as a tuple: values the compiler can keep in registers (an array could
    alias the output arrays, forcing a reload after every store)."""
    return (p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7], p[8], p[9], p[10], p[11], p[12],
            p[13], p[14], p[15], p[16], p[17], p[18], p[19], p[20], p[21], p[22], p[23], p[24],
            p[25], p[26], p[27], p[28], p[29], p[30], p[31], p[32], p[33], p[34], p[35], p[36],
            p[37], p[38], p[39], p[40], p[41], p[42], p[43], p[44], p[45], p[46], p[47], p[48],
            p[49], p[50], p[51], p[52], p[53], p[54], p[55], p[56], p[57], p[58], p[59])


@njit(cache=True, error_model="numpy")
def st_from_array(a):
    """The state tuple from the co-simulation state array (layout S_* of models.layout).

    Parameters
    ----------
    a : ndarray
        State array of length NS.

    Returns
    -------
    tuple
        The 24 state values :func:`advance` takes.
    """
    return (a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7], a[8], a[9], a[10], a[11], a[12],
            a[13], a[14], a[15], a[16], a[17], a[18], a[19], a[20], a[21], a[22], a[23])


@njit(cache=True, error_model="numpy")
def st_to_array(st, a):
    """Store a state tuple into the co-simulation state array (in place).

    Parameters
    ----------
    st : tuple
        State tuple as :func:`advance` returns it.
    a : ndarray
        State array of length NS, overwritten.
    """
    a[0] = st[0]
    a[1] = st[1]
    a[2] = st[2]
    a[3] = st[3]
    a[4] = st[4]
    a[5] = st[5]
    a[6] = st[6]
    a[7] = st[7]
    a[8] = st[8]
    a[9] = st[9]
    a[10] = st[10]
    a[11] = st[11]
    a[12] = st[12]
    a[13] = st[13]
    a[14] = st[14]
    a[15] = st[15]
    a[16] = st[16]
    a[17] = st[17]
    a[18] = st[18]
    a[19] = st[19]
    a[20] = st[20]
    a[21] = st[21]
    a[22] = st[22]
    a[23] = st[23]


# ---- Bouc-Wen hysteresis ---------------------------------------------------------------------
BW_SUBSTEPS = 4  # parts of a sample's travel over which z is advanced (TR-BDF2 each)
_TRG = 2.0 - math.sqrt(2.0)  # TR-BDF2's stage point


@njit(cache=True, error_model="numpy")
def bw_phi(z, s, A, beta, gamma, n):
    """dz/dx = A - (beta s sign(z) + gamma) |z|^n for the motion direction s = +-1 and its
    derivative in z (n >= 1)."""
    az = abs(z)
    if az == 0.0:
        return A, 0.0
    sz = 1.0 if z > 0.0 else -1.0
    c = beta * s * sz + gamma
    if n == 1.0:
        return A - c * az, -c * sz
    # |z|^(n-1): n = 2 (Spencer's) without a pow (az ** 1.0 is az exactly: the same numbers)
    azn1 = az if n == 2.0 else az ** (n - 1.0)
    return A - c * azn1 * az, -c * n * azn1 * sz


@njit(cache=True, error_model="numpy")
def bw_stage(a, b, s, A, beta, gamma, n, zguess):
    """The root of g(z) = z - a - b phi_s(z) (b of the sign s): g' = 1 - b phi' >= 1 for
    beta >= |gamma|, so g is increasing and its one root is bracketed as it is approached;
    Newton, bisecting whenever a step leaves the bracket.

    For n = 1 and n = 2 (Spencer's) the root is written out: with r = a + b A (the root has
    its sign, g(0) = -r) and Q = b (beta s sign(r) + gamma) sign(r) >= 0 the coefficient of
    |z|^n, g = 0 reads |z| + Q |z|^n = |r|, so |z| = |r| / (1 + Q) (n = 1) or
    |z| = 2 |r| / (1 + sqrt(1 + 4 Q |r|)) (n = 2, the form without cancellation); the same
    root Newton converges to (to rounding), without its iterations.  Where Q < 0 (beta below
    |gamma|: not dissipative) Newton's iteration is kept."""
    if n == 1.0 or n == 2.0:
        r = a + b * A
        if r == 0.0:
            return 0.0
        sr = 1.0 if r > 0.0 else -1.0
        q = b * (beta * s * sr + gamma) * sr
        if q >= 0.0:
            ar = abs(r)
            if n == 1.0:
                return sr * ar / (1.0 + q)
            return sr * 2.0 * ar / (1.0 + math.sqrt(1.0 + 4.0 * q * ar))
    z = zguess
    lo = -np.inf
    hi = np.inf
    for _ in range(200):
        ph, dph = bw_phi(z, s, A, beta, gamma, n)
        g = z - a - b * ph
        if g == 0.0:
            return z
        if g > 0.0:
            if z < hi:
                hi = z
        elif z > lo:
            lo = z
        dg = 1.0 - b * dph
        if dg < 1.0:
            dg = 1.0
        zn = z - g / dg
        if not (lo < zn < hi) and lo > -np.inf and hi < np.inf:
            zn = 0.5 * (lo + hi)
        if abs(zn - z) <= 1e-15 * (abs(z) + abs(a)) + 1e-300:
            return zn
        z = zn
    return z


@njit(cache=True, error_model="numpy")
def bw_advance(z, dx, A, beta, gamma, n):
    """z after a travel dx of the input (TR-BDF2 in x over BW_SUBSTEPS parts)."""
    if dx == 0.0:
        return z
    s = 1.0 if dx > 0.0 else -1.0
    hx = dx / BW_SUBSTEPS
    g = _TRG
    w1 = 1.0 / (g * (2.0 - g))
    w0 = (1.0 - g) * (1.0 - g) / (g * (2.0 - g))
    wb = (1.0 - g) / (2.0 - g)
    for _ in range(BW_SUBSTEPS):
        ph0 = bw_phi(z, s, A, beta, gamma, n)[0]
        zg = bw_stage(z + 0.5 * g * hx * ph0, 0.5 * g * hx, s, A, beta, gamma, n, z + g * hx * ph0)
        z = bw_stage(w1 * zg - w0 * z, wb * hx, s, A, beta, gamma, n, zg)
    return z


# ---- Spencer's modified Bouc-Wen MR damper ---------------------------------------------------
# largest internal sub-step [s] of its TR-BDF2 scheme (set by the time, never by the stiffness)
SP_H = 2.5e-3


@njit(cache=True, error_model="numpy")
def sp_stage(aw, az, q, c1xd, al, k0, dd, A, beta, gamma, n):
    """One implicit stage of Spencer's model in w = x - y: the root of
    R(w) = (w - aw) / q - (c1 x' - al z(w) - k0 w) / (c0 + c1), z(w) = az + (w - aw) phi(z)
    (the hysteretic variable over the stage's travel w - aw, solved by :func:`bw_stage`).
    R is increasing but for the z term, which is bounded by max(|az|, z_y): the root lies
    between the two lines that bound R, and a safeguarded Newton finds it whatever the
    stiffness (alpha A + k0) / (c0 + c1).  A Newton step beyond the bracket goes first to the
    bound it passed, then the bracket is halved: where z stays on its bound |az| over the stage
    (a saturated hysteretic force) the bounding line is exact and the root lies on it, which a
    step lands on to within rounding (halving from there took some 35 iterations, a third of
    the stages of a stiff device).  Returns (w, z)."""
    zy = A / (beta + gamma)
    zy = zy if n == 1.0 else (math.sqrt(zy) if n == 2.0 else zy ** (1.0 / n))
    zb = max(abs(az), zy)
    slope = 1.0 / q + k0 / dd
    base = aw / q + c1xd / dd
    lo = (base - al * zb / dd) / slope
    hi = (base + al * zb / dd) / slope
    w = aw + q * (c1xd - al * az - k0 * aw) / dd / (1.0 + q * k0 / dd)
    if not (lo <= w <= hi):
        w = 0.5 * (lo + hi)
    z = az
    at_lo = False
    at_hi = False
    for _ in range(100):
        b = w - aw
        s = 1.0 if b >= 0.0 else -1.0
        z = bw_stage(az, b, s, A, beta, gamma, n, z)
        r = b / q - (c1xd - al * z - k0 * w) / dd
        if r == 0.0:
            return w, z
        if r > 0.0:
            hi = w
        else:
            lo = w
        ph, dph = bw_phi(z, s, A, beta, gamma, n)
        den = 1.0 - b * dph
        if den < 1.0:
            den = 1.0
        dr = slope + al / dd * ph / den
        wn = w - r / dr if dr > 0.0 else 0.5 * (lo + hi)
        # converged (a step within rounding of w: it may not leave w at all) before the
        # bracket is asked, or a last step below the ulp would be taken for one outside it
        tol = 1e-14 * (abs(w) + abs(aw)) + 1e-300
        if abs(wn - w) <= tol or hi - lo <= tol:
            b = wn - aw
            z = bw_stage(az, b, 1.0 if b >= 0.0 else -1.0, A, beta, gamma, n, z)
            return wn, z
        if not (lo < wn < hi):
            if wn <= lo and not at_lo:
                wn, at_lo = lo, True
            elif wn >= hi and not at_hi:
                wn, at_hi = hi, True
            else:
                wn = 0.5 * (lo + hi)
        w = wn
    return w, z


@njit(cache=True, error_model="numpy", inline="always")
def sp_input(p, u0, v0, sv, tau):
    """The filtered control input u at tau [s] into an interval that starts at u0 with the
    command v = v0 + sv tau: the exact solution of u' = -eta (u - v),
    u = v - sv (1 - e^(-eta tau)) / eta + (u0 - v0) e^(-eta tau) (stable however large eta;
    eta = 0: no filter, u = v)."""
    eta = p[P_SPETA]
    if eta <= 0.0:
        return v0 + sv * tau
    e = math.exp(-eta * tau)
    return v0 + sv * tau + sv * math.expm1(-eta * tau) / eta + (u0 - v0) * e


@njit(cache=True, error_model="numpy", inline="always")
def sp_coefficients(p, u):
    """Spencer's alpha [N/m], c0 and c1 [N s/m] at the filtered input u, each affine in u
    (held at 0, c1 at 1 N s/m, where the affine law would go below)."""
    al = max(p[P_SPAL] + p[P_SPALB] * u, 0.0)
    c0 = max(p[P_SPC0] + p[P_SPC0B] * u, 0.0)
    c1 = max(p[P_SPC1] + p[P_SPC1B] * u, 1.0)
    return al, c0, c1


@njit(cache=True, error_model="numpy")
def sp_advance(p, w, z, dt, U0, U1, hinv, u0, v0, v1):
    """Spencer's internal state (w = x - y, z) over a sample interval of length dt [s] in
    which the rod speed moves linearly, x'(tau) = U0 + U1 tau, and the commanded input from
    v0 to v1: TR-BDF2 in time over ceil(dt hinv) equal sub-steps (L-stable, second order;
    each stage :func:`sp_stage` with alpha, c0 and c1 at the filtered input of its own time,
    :func:`sp_input`).  Returns (w, z, w', u, c1) at the interval's end."""
    k0 = p[P_SPK0]
    A = p[P_SPA]
    gam = p[P_SPG]            # the kernel's beta: the |w'| term (dissipative for >= |beta|)
    bet = p[P_SPBR] * gam     # the kernel's gamma: the w' term
    n = p[P_SPN]
    sv = (v1 - v0) / dt
    nsub, h = _substeps(dt, hinv, 0.0, 0.0)
    g = _TRG
    w1c = 1.0 / (g * (2.0 - g))
    w0c = (1.0 - g) * (1.0 - g) / (g * (2.0 - g))
    wb = (1.0 - g) / (2.0 - g)
    gd = 0.0
    al, c0, c1 = sp_coefficients(p, u0)
    for i in range(nsub):
        ts = h * i
        dd = c0 + c1
        g0 = (c1 * (U0 + U1 * ts) - al * z - k0 * w) / dd
        ph0 = bw_phi(z, 1.0 if g0 >= 0.0 else -1.0, A, gam, bet, n)[0]
        q = 0.5 * g * h
        al, c0, c1 = sp_coefficients(p, sp_input(p, u0, v0, sv, ts + g * h))
        wg, zg = sp_stage(w + q * g0, z + q * ph0 * g0, q, c1 * (U0 + U1 * (ts + g * h)), al,
                          k0, c0 + c1, A, gam, bet, n)
        aw = w1c * wg - w0c * w
        az = w1c * zg - w0c * z
        q = wb * h
        al, c0, c1 = sp_coefficients(p, sp_input(p, u0, v0, sv, ts + h))
        w, z = sp_stage(aw, az, q, c1 * (U0 + U1 * (ts + h)), al, k0, c0 + c1, A, gam, bet, n)
        gd = (w - aw) / q
    return w, z, gd, sp_input(p, u0, v0, sv, dt), c1


# ---- LuGre friction through a free play ------------------------------------------------------
@njit(cache=True, error_model="numpy")
def lg_level(p, v, dirn):
    """The LuGre friction level g(v) = F_c + (F_s - F_c) exp(-(v / v_s)^2) [N] (Stribeck) of
    sliding in the direction ``dirn`` (+1 forwards; -1 backwards: the compression levels when
    they differ)."""
    r = v / p[P_LGVS]
    if dirn < 0.0 and p[P_LGAS] > 0.0:
        return p[P_LGFCC] + (p[P_LGFSC] - p[P_LGFCC]) * math.exp(-r * r)
    return p[P_LGFC] + (p[P_LGFS] - p[P_LGFC]) * math.exp(-r * r)


@njit(cache=True, error_model="numpy")
def lg_advance(p, z, e, side, dx, v):
    """The LuGre bristle deflection z [m], the slider's gap e [m] and the side in contact
    (+1, -1; 0 in the gap) after a rod travel dx [m] at the speed v [m/s] (the interval's mean:
    the Stribeck level g(v) is held over it).

    In contact the slider moves with the rod, and in its travel s the bristle obeys
    dz/ds = 1 - sigma0 sign(s') z / g, whose exact solution for g held is
    z = z_ss + (z0 - z_ss) exp(-|ds| sigma0 / g), z_ss = sign(ds) g / sigma0: exact however
    stiff the bristles.  Pushed back, the bristle unloads; where its force reaches zero (after
    the travel (g / sigma0) ln(1 + sigma0 |z| / g)) the rod leaves the slider, which rests, and
    crosses the gap of 2 play at zero force before it meets the slider's other side."""
    if dx == 0.0:
        return z, e, side
    # the bristle's sliding deflection g / sigma0, in each direction of sliding
    zgp = lg_level(p, v, 1.0) / p[P_LGS0]
    zgn = lg_level(p, v, -1.0) / p[P_LGS0]
    hb = p[P_LGB]
    rest = dx
    for _ in range(4):   # at most: unload, cross the gap, load
        if rest == 0.0:
            break
        sgn = 1.0 if rest > 0.0 else -1.0
        zg = zgp if sgn > 0.0 else zgn
        if side == 0.0:
            room = sgn * hb - e
            if abs(rest) < abs(room):
                e += rest
                rest = 0.0
            else:
                e = sgn * hb
                rest -= room
                side = sgn
        elif sgn == side:
            z = sgn * zg + (z - sgn * zg) * math.exp(-abs(rest) / zg)
            rest = 0.0
        else:
            dstar = zg * math.log1p(abs(z) / zg)
            if abs(rest) < dstar:
                z = sgn * zg + (z - sgn * zg) * math.exp(-abs(rest) / zg)
                rest = 0.0
            else:
                rest -= sgn * dstar
                z = 0.0
                side = 0.0
    return z, e, side


@njit(cache=True, error_model="numpy", inline="always")
def bw_force(p, x, z):
    """The Bouc-Wen element's force alpha k x + (1 - alpha) k z [N]."""
    return p[P_BWK] * (p[P_BWAL] * x + (1.0 - p[P_BWAL]) * z)


@njit(cache=True, error_model="numpy")
def init_state(p, lp, t0, x0, tin0, has_t, u0):
    """Start at rest in static equilibrium: s(x0 - x_d) = k_par x_d + f_par (closed form), the
    filtered control input at the command u0.  Returns the state tuple (see the S_* layout)."""
    kt = p[P_KT]
    kc = p[P_KC]
    play = p[P_PLAY]
    kp = p[P_KPAR]
    fp = p[P_FPAR]
    if p[P_RIGID] > 0.0:
        xd = x0
    elif kp == 0.0:
        if fp > 0.0:
            xd = x0 - (play + fp / kt)
        elif fp < 0.0:
            xd = x0 - (-play + fp / kc)
        else:
            xd = x0
    else:
        xd_t = (kt * (x0 - play) - fp) / (kt + kp)
        xd_c = (kc * (x0 + play) - fp) / (kc + kp)
        xd_0 = -fp / kp
        if x0 - xd_t > play:
            xd = xd_t
        elif x0 - xd_c < -play:
            xd = xd_c
        else:
            xd = xd_0
    if has_t:
        temp = tin0
    elif p[P_THM] > 0.0:
        temp = p[P_TAMB]
    else:
        temp = p[P_TREF]
    tin = tin0 if has_t else 0.0
    sp = pos_opening(xd, p[P_XH], p[P_XW]) if p[P_POS] > 0.0 else 0.0
    if p[P_RIGID] > 0.0:
        f = kp * x0 + fp
        if p[P_BW] > 0.0:
            f += bw_force(p, x0, 0.0)
    else:
        f = spring_eval(x0 - xd, kt, kc, play)[0]
    # (t, x, tprev, xprev, xd, vd, g, q, sf, dir, sp, temp, tin, f, n, dv, ee, el, cl, z, u,
    #  uin, e, side): the LuGre slider starts centred in its play (in contact if it has none)
    return (t0, x0, t0, x0, xd, 0.0, 0.0, 0.0, 0.0, 0.0, sp, temp, tin, f, 0.0, 0.0, 0.0, 0.0,
            secant(0.0, lp), 0.0, u0, u0, 0.0, 0.0)


@njit(cache=True, error_model="numpy")
def _scale(p, temp, sf, sp):
    sc = 1.0
    if p[P_KAPPA] != 0.0:
        sc = 1.0 - p[P_KAPPA] * (temp - p[P_TREF])
        if sc < 0.05:
            sc = 0.05
    if p[P_FSD] > 0.0:
        sc *= 1.0 - sf * (1.0 - p[P_FSDR])
    if p[P_POS] > 0.0:
        sc *= 1.0 - sp * (1.0 - p[P_POSR])
    return sc


@njit(cache=True, error_model="numpy")
def _relax(s, target, dt, tau):
    return target + (s - target) * math.exp(-dt / tau)


# the FSD valve counts as settled when its opening is within this of its target: an interval
# then needs no valve sub-steps (P_HSET), the law's scale being off by at most (1 - r_f) times
# this (the fixed sub-step of a tenth of tau_valve leaves 1e-3 to 1e-2 of the force)
FSD_SETTLED = 1e-6
# the FSD reversal's zero speed, as a share of v_reverse (above round-off, below any flow)
FSD_ZERO = 1e-3

# the unit linear law f = v: with the valve lag the dashpot is sc * c_lag * v on a sub-step
_LPU = np.array([1.0, 0.0, 0.0, 1.0, 1.0])


@njit(cache=True, error_model="numpy")
def secant(v, lp):
    """The law's secant coefficient law(v) / v [N s/m] (its slope at v = 0 there): the damping
    coefficient of the valve when it has settled at the speed v."""
    if abs(v) < 1e-9:
        return law_piece(0.0, 1 if v >= 0.0 else -1, lp)[1]
    return law_pwl(v, lp)[0] / v


@njit(cache=True, error_model="numpy")
def law_inverse(F, v, lp):
    """The velocity at which the (monotone, piecewise-linear) law gives the force F, walked
    piece by piece from the guess v."""
    fl, s, lo, hi = law_piece(v, 1, lp)
    for _ in range(MAX_PIECES):
        if s <= 0.0:
            return v
        w = v + (F - fl) / s
        if w > hi:
            v = hi
            fl, s, lo, hi = law_piece(v, 1, lp)
        elif w < lo:
            v = lo
            fl, s, lo, hi = law_piece(v, -1, lp)
        else:
            return w
    return v


@njit(cache=True, error_model="numpy")
def lag_target(F, v, lp):
    """The coefficient the main valve settles at under its present pressure: the law's secant
    at the speed where the law gives the force F the valve now carries (v: a guess)."""
    w = law_inverse(F, v, lp)
    if abs(w) < 1e-9:
        return secant(w, lp)
    return F / w


@njit(cache=True, error_model="numpy")
def _lag(c0, tgt0, tgt1, h, tau):
    """First-order lag tau c' = T(t) - c over h, exact for a target T moving linearly from tgt0
    to tgt1.  Returns c at the end and its mean over h (the coefficient the sub-step uses)."""
    r = h / tau
    em = -math.expm1(-r)          # 1 - e^-r
    e = 1.0 - em
    if r > 1e-3:
        w = em / r                # (1 - e^-r) / r
        u = (1.0 - w) / r
    else:                         # their series (no cancellation)
        w = 1.0 - r * (0.5 - r * (1.0 / 6.0 - r / 24.0))
        u = 0.5 - r * (1.0 / 6.0 - r / 24.0)
    dT = tgt1 - tgt0
    c1 = tgt1 + (c0 - tgt0) * e - dT * w
    # mean of c over the step: the mean target plus the mean of the decaying parts
    cm = 0.5 * (tgt0 + tgt1) + (c0 - tgt0) * w - dT * u
    return c1, cm


@njit(cache=True, error_model="numpy")
def _fsd_direction(d, v0, v, vrev):
    """The FSD reservoir's direction state over one sub-step, v0 -> v: (new state, whether
    the speed changed direction, the fraction of the sub-step at which it did).

    The state is the sign of the stroke, 1 when armed (its speed passed v_reverse since the
    last reversal), 0.5 while not yet, 0 at rest before the first stroke.  The speed changes
    direction when it reaches zero from an armed stroke, or crosses zero from one not yet
    armed (the seed: the chamber refills as soon as the speed changes sign); the arming
    keeps noise around v = 0 at rest, or a piston standing in a free play, from counting
    again and again; "zero" is within FSD_ZERO v_reverse of it (round-off).  The first stroke
    from rest starts the clock at v_reverse."""
    if d == 0.0:
        if v > vrev or v < -vrev:
            nd = 1.0 if v > 0.0 else -1.0
            theta = 1.0
            if v != v0:
                theta = min(max((nd * vrev - v0) / (v - v0), 0.0), 1.0)
            return nd, True, theta
        return d, False, 1.0
    sg = 1.0 if d > 0.0 else -1.0
    armed = abs(d) > 0.75
    vz = FSD_ZERO * vrev  # "zero": a piston standing in a free play is at +-1e-18 m/s
    if (armed and sg * v <= vz) or (not armed and sg * v < -vz):
        nd = -sg if abs(v) > vrev else -0.5 * sg
        theta = (sg * v0 - vz) / (sg * v0 - sg * v) if sg * v0 > vz else 0.0
        return nd, True, min(max(theta, 0.0), 1.0)
    if not armed and sg * v > vrev:
        return sg, False, 1.0
    return d, False, 1.0


@njit(cache=True, error_model="numpy")
def _fsd_update(p, h, decay, q0, s0, d, v0, v):
    """Reservoir bookkeeping over one sub-step from the piston velocity going v0 -> v.

    Events inside the sub-step (a reversal, the reservoir running empty) are located by linear
    interpolation, and the valve opening is relaxed exactly on each side of the event
    (``decay`` = exp(-h / tau_valve)).  Returns the new (q, s_f, direction)."""
    tau = p[P_TAUV]
    nd, rev, theta = _fsd_direction(d, v0, v, p[P_VREV])
    tgt = 1.0 if q0 >= 1.0 else 0.0
    if rev:
        # reversal: the reservoir refills at once, the valve closes
        s1 = _relax(s0, tgt, theta * h, tau)
        return (1.0 - theta) * h / p[P_TOPEN], _relax(s1, 0.0, (1.0 - theta) * h, tau), nd
    if nd != 0.0:
        q1 = q0 + h / p[P_TOPEN]
        if q0 < 1.0 <= q1:
            theta = (1.0 - q0) / (q1 - q0)
            s1 = _relax(s0, 0.0, theta * h, tau)
            s1 = _relax(s1, 1.0, (1.0 - theta) * h, tau)
        else:
            s1 = tgt + (s0 - tgt) * decay
        return (q1 if q1 < 2.0 else 2.0), s1, nd
    return q0, tgt + (s0 - tgt) * decay, d


@njit(cache=True, error_model="numpy")
def _thermal(p, h, temp, v, fv):
    """Lumped thermal mass, explicit Euler (time constant of minutes)."""
    return temp + h * (fv * v - p[P_GTH] * (temp - p[P_TAMB])) / p[P_CTH]


@njit(cache=True, error_model="numpy", inline="always")
def _substeps(dt, hinv, dx, dxinv):
    """Number and length of the internal sub-steps of a sample interval of length dt [s] over
    which the input moves by dx [m]: at most 1 / hinv in time and 1 / dxinv in stroke."""
    nsub = 1
    r = max(dt * hinv, abs(dx) * dxinv)
    if r > 1.0 + 1e-9:
        nsub = int(math.ceil(r - 1e-9))
    return nsub, (dt if nsub == 1 else dt / nsub)


@njit(cache=True, error_model="numpy", inline="always")
def _pos_dxinv(p, x0, x1, xd):
    """The position by-pass's 1 / stroke per sub-step over a sample interval from x0 to x1
    with the piston at xd: 0 (no sub-steps of its own) when the piston cannot reach the
    by-pass's ramp within the interval, where its opening is exactly 0 or 1 and sub-steps
    would give the same force.  The piston stays within the input's range widened by the
    spring deflection, which grows at most as fast as the input moves (the piston moves with
    the force); the margin doubles that and adds half a ramp width."""
    if p[P_DXINV] == 0.0:
        return 0.0
    lo = min(abs(x0), abs(x1))
    hi = max(abs(x0), abs(x1))
    if x0 * x1 < 0.0:
        lo = 0.0
    reach = 2.0 * (abs(x0 - xd) + abs(x1 - x0)) + 0.5 * p[P_XW]
    if hi + reach < p[P_XH] - 0.5 * p[P_XW] or lo - reach > p[P_XH] + 0.5 * p[P_XW]:
        return 0.0
    return p[P_DXINV]


@njit(cache=True, error_model="numpy", inline="always")
def _valves_predicted(p, fsd, pos, q, sf, decay, xd_guess):
    """Valve openings predicted for a sub-step (FSD relaxing towards its target by its end,
    position valve at the piston position extrapolated to the sub-step's middle: the opening
    the sub-step is solved with is the one at the middle of the piston's travel, the midpoint
    rule, second order in the stroke per sub-step)."""
    sfp = 0.0
    if fsd:
        tgt = 1.0 if q >= 1.0 else 0.0
        sfp = tgt + (sf - tgt) * decay
    spp = 0.0
    if pos:
        spp = pos_opening(xd_guess, p[P_XH], p[P_XW])
    return sfp, spp


@njit(cache=True, error_model="numpy", inline="always")
def _valves_corrected(p, fsd, pos, h, decay, q, sf, dr, v0, v, xd_end, sfp, spp):
    """The valve states from the solved sub-step (FSD at its end; the position valve at
    ``xd_end``, the middle of the piston's solved travel); ``redo`` when they moved from the
    prediction (the sub-step is then solved once more with them)."""
    redo = False
    if pos:
        sp2 = pos_opening(xd_end, p[P_XH], p[P_XW])
        if abs(sp2 - spp) > 1e-12:
            spp = sp2
            redo = True
    if fsd:
        q, sf, dr = _fsd_update(p, h, decay, q, sf, dr, v0, v)
        if abs(sf - sfp) > 1e-12:
            sfp = sf
            redo = True
    return q, sf, dr, sfp, spp, redo


@njit(cache=True, error_model="numpy")
def advance(st, p, lp, t1, x1, tin1, has_t, u1):
    """Advance the model from the state's time to t1 with the input moving linearly to x1
    (and the commanded control input to u1).  ``st`` is the state tuple, ``p`` the parameter
    tuple.  Returns (force at t1, new state)."""
    (t0, x0, tprev, xprev, xd, vd, g, q, sf, dr, sp, temp, tin0, _f, n, dv, ee, el, cl, z, uf,
     uin, lge, lgc) = st
    if p[P_SP] <= 0.0:
        uf = u1   # the filter is Spencer's: any other model keeps the command as it is
    dt = t1 - t0
    m = p[P_MASS]
    lag = p[P_TAUL] > 0.0
    tau_l = p[P_TAUL]
    # with the valve lag the dashpot is sc * c_lag * v: the unit law scaled by the coefficient
    lpk = _LPU if lag else lp
    fsd = p[P_FSD] > 0.0
    pos = p[P_POS] > 0.0
    thm = p[P_THM] > 0.0
    if p[P_RIGID] > 0.0:
        h = dt
        if n >= 1.0:
            h1 = t0 - tprev
            # second-order backward difference on a non-uniform grid
            a = (2.0 * h + h1) / (h * (h + h1))
            b = -(h + h1) / (h * h1)
            c = h / (h1 * (h + h1))
            v = a * x1 + b * x0 + c * xprev
        else:
            v = (x1 - x0) / h
        if has_t:
            temp = tin1
        if pos:
            sp = pos_opening(x1, p[P_XH], p[P_XW])
        if fsd:
            q, sf, dr = _fsd_update(p, h, math.exp(-h / p[P_TAUV]), q, sf, dr, vd, v)
        sc = _scale(p, temp, sf, sp)
        fv = sc * law_pwl(v, lp)[0]
        if p[P_FC] != 0.0 or p[P_FCC] != 0.0:
            fv += friction_eval(v, p[P_FC], p[P_FCC], p[P_VEPS], p[P_FRAMP])[0]
        if thm:
            temp = _thermal(p, h, temp, v, fv)
        dv = v - vd
        xd = x1
        vd = v
        force = fv + p[P_KPAR] * x1 + p[P_FPAR]
        if p[P_BW] > 0.0:
            z = bw_advance(z, x1 - x0, p[P_BWA], p[P_BWB], p[P_BWG] * p[P_BWB], p[P_BWN])
            force += bw_force(p, x1, z)
        if p[P_LG] > 0.0:
            z, lge, lgc = lg_advance(p, z, lge, lgc, x1 - x0, (x1 - x0) / h)
            force += p[P_LGS0] * z
        if p[P_SP] > 0.0:
            # the rod speed over the interval: the quadratic through this and the last two
            # samples (its end value is v, the backward difference above)
            s2 = (x1 - x0) / h
            U1 = 2.0 * (s2 - (x0 - xprev) / (t0 - tprev)) / (h + t0 - tprev) if n >= 1.0 \
                else 0.0
            U0 = s2 - 0.5 * U1 * h
            w, z, gw, uf, c1 = sp_advance(p, x0 - st[S_XD], z, h, U0, U1, p[P_HINV], uf, uin,
                                          u1)
            xd = x1 - w                   # y, the internal displacement
            vd = (U0 + U1 * h) - gw       # y'
            force += c1 * vd              # F = c1 y' (+ k1 x, the parallel stiffness)
    elif m == 0.0:
        # the input over the interval: the quadratic through this and the last two samples
        # (causal; linear on the first step), so that a stiff damper sees the velocity at the
        # sample, not the mean velocity of the interval half a sample earlier
        s2 = (x1 - x0) / dt
        if n >= 1.0:
            h1 = t0 - tprev
            U1 = 2.0 * (s2 - (x0 - xprev) / h1) / (dt + h1)
        else:
            U1 = 0.0
        U0 = s2 - 0.5 * U1 * dt
        # a law scaled by valves or temperature: the velocity is found again each sub-step
        scaled = fsd or pos or p[P_KAPPA] != 0.0 or lag
        # the FSD valve settled (its opening within FSD_SETTLED of its target) and no
        # reservoir running empty in the interval: the valve's sub-step is not needed, the
        # scheme is exact but for that opening (P_HSET); a reversal is seen after the
        # interval is solved, which is then solved again at P_HINV from its start
        hinv = p[P_HINV]
        settled = False
        if fsd and not lag:
            tgt = 1.0 if q >= 1.0 else 0.0
            if abs(sf - tgt) <= FSD_SETTLED and (q >= 1.0 or q + dt / p[P_TOPEN] < 1.0):
                settled = True
                hinv = p[P_HSET]
        dr_in = dr
        for attempt in range(2):
            if attempt == 1:  # from the interval's start again
                xd, vd, g, q, sf, dr = st[S_XD], st[S_VD], st[S_G], st[S_Q], st[S_SF], st[S_DIR]
                sp, temp, dv, ee, el, cl = (st[S_SP], st[S_TEMP], st[S_DV], st[S_EE], st[S_EL],
                                            st[S_CL])
            nsub, h = _substeps(dt, hinv, x1 - x0, _pos_dxinv(p, x0, x1, xd))
            decay = math.exp(-h / p[P_TAUV]) if fsd else 0.0
            ih = 1.0 / h
            for i in range(nsub):
                ts = h * i
                xs = x0 + (U0 + 0.5 * U1 * ts) * ts
                u0 = U0 + U1 * ts
                xa = x1 if i == nsub - 1 else x0 + (U0 + 0.5 * U1 * (ts + h)) * (ts + h)
                if has_t:
                    temp = tin0 + (tin1 - tin0) * ((i + 1.0) / nsub)
                d0 = xs - xd
                v0 = vd
                sfp, spp = _valves_predicted(p, fsd, pos, q, sf, decay, xd + 0.5 * h * v0)
                sc = _scale(p, temp, sfp, spp) if scaled else 1.0
                cm = 1.0
                if lag:  # predicted: the coefficient relaxing towards the target of the force now
                    # (the dashpot's share of the spring force, per unit of valve scaling)
                    fd0 = (spring_eval(d0, p[P_KT], p[P_KC], p[P_PLAY])[0] - p[P_KPAR] * xd
                           - p[P_FPAR] - friction_eval(v0, p[P_FC], p[P_FCC], p[P_VEPS],
                                                       p[P_FRAMP])[0]) / sc
                    tl0 = lag_target(fd0, v0, lp)
                    cm = _lag(cl, tl0, tl0, h, tau_l)[1]
                d1, v, fv, g, ee, el = _exact_substep(h, xs, u0, U1, d0, v0, sc * cm, p, lpk, scaled,
                                                      ih, g, ee, el)
                q, sf, dr, sfp, spp, redo = _valves_corrected(p, fsd, pos, h, decay, q, sf, dr, v0,
                                                              v, 0.5 * (xd + xa - d1), sfp, spp)
                if lag:  # corrected: the target moving to the one of the solved force
                    fd1 = (fv - friction_eval(v, p[P_FC], p[P_FCC], p[P_VEPS], p[P_FRAMP])[0]) / sc
                    cl1, cm1 = _lag(cl, tl0, lag_target(fd1, v, lp), h, tau_l)
                    if abs(cm1 - cm) > 1e-12 * abs(cm):
                        redo = True
                    cm = cm1
                if redo:
                    sc = _scale(p, temp, sfp, spp)
                    # redo (True here) rather than the literal True: one specialization of
                    # _exact_substep, not two (a literal is typed apart: 2.6 s more to compile)
                    d1, v, fv, g, ee, el = _exact_substep(h, xs, u0, U1, d0, v0, sc * cm, p, lpk,
                                                          redo, ih, g, ee, el)
                if lag:
                    cl = cl1
                xd = xa - d1
                sp = pos_opening(xd, p[P_XH], p[P_XW]) if pos else spp
                dv = v - v0
                vd = v
                if thm:
                    temp = _thermal(p, h, temp, v, fv)
            if not (settled and (dr > 0.0) != (dr_in > 0.0)):
                break
            # a reversal fell in the interval: its time, which starts the reservoir's clock
            # (and closes an open valve), is located on the valve's sub-steps
            hinv = p[P_HINV]
        force = spring_eval(x1 - xd, p[P_KT], p[P_KC], p[P_PLAY])[0]
    else:
        nsub, h = _substeps(dt, p[P_HINV], x1 - x0, _pos_dxinv(p, x0, x1, xd))
        decay = math.exp(-h / p[P_TAUV]) if fsd else 0.0
        dx = (x1 - x0) / nsub if nsub > 1 else x1 - x0
        for i in range(nsub):
            xa = x1 if i == nsub - 1 else x0 + dx * (i + 1.0)
            if has_t:
                temp = tin0 + (tin1 - tin0) * ((i + 1.0) / nsub)
            xd0 = xd
            v0 = vd
            g0 = g
            sfp, spp = _valves_predicted(p, fsd, pos, q, sf, decay, xd0 + 0.5 * h * v0)
            sc = _scale(p, temp, sfp, spp)
            cm = 1.0
            if lag:  # the piston speed is a state here: the valve's force is c v0
                tl0 = lag_target(cl * v0, v0, lp)
                cm = _lag(cl, tl0, tl0, h, tau_l)[1]
            v, g, fv = _solve(v0 + dv, m, h, v0, g0, xd0, xa, p, lpk, sc * cm)
            q, sf, dr, sfp, spp, redo = _valves_corrected(p, fsd, pos, h, decay, q, sf, dr, v0,
                                                          v, xd0 + 0.25 * h * (v0 + v), sfp, spp)
            if lag:
                cp = _lag(cl, tl0, tl0, h, tau_l)[0]
                cl1, cm1 = _lag(cl, tl0, lag_target(cp * v, v, lp), h, tau_l)
                if abs(cm1 - cm) > 1e-12 * abs(cm):
                    redo = True
                cm = cm1
            if redo:
                sc = _scale(p, temp, sfp, spp)
                v, g, fv = _solve(v, m, h, v0, g0, xd0, xa, p, lpk, sc * cm)
            if lag:
                cl = cl1
            xd = xd0 + 0.5 * h * (v0 + v)
            sp = pos_opening(xd, p[P_XH], p[P_XW]) if pos else spp
            dv = v - v0
            vd = v
            if thm:
                temp = _thermal(p, h, temp, v, fv)
        force = spring_eval(x1 - xd, p[P_KT], p[P_KC], p[P_PLAY])[0]
    return force, (t1, x1, t0, x0, xd, vd, g, q, sf, dr, sp, temp, tin1, force, n + 1.0, dv, ee,
                   el, cl, z, uf, u1, lge, lgc)


@njit(cache=True, error_model="numpy", nogil=True)
def simulate_kernel(t, x, tin, has_t, u, has_u, parr, lp, force, rec, want_rec):
    """Batch simulation over a whole record (fills ``force`` and, if asked, ``rec``); ``u``
    the commanded control input per sample when ``has_u`` (else 0)."""
    p = ptuple(parr)
    st = init_state(p, lp, t[0], x[0], tin[0] if has_t else 0.0, has_t, u[0] if has_u else 0.0)
    force[0] = st[S_F]
    if want_rec:
        _record(st, rec, 0)
    for n in range(1, t.shape[0]):
        fn, st = advance(st, p, lp, t[n], x[n], tin[n] if has_t else 0.0, has_t,
                         u[n] if has_u else 0.0)
        force[n] = fn
        if want_rec:
            _record(st, rec, n)


@njit(cache=True, error_model="numpy")
def _record(st, rec, n):
    rec[n, REC_XD] = st[S_XD]
    rec[n, REC_VD] = st[S_VD]
    rec[n, REC_SF] = st[S_SF]
    rec[n, REC_SP] = st[S_SP]
    rec[n, REC_T] = st[S_TEMP]
    rec[n, REC_Q] = st[S_Q]
    rec[n, REC_Z] = st[S_Z]
    rec[n, REC_U] = st[S_U]


@njit(cache=True, error_model="numpy")
def init_state_array(a, parr, lp, t0, x0, tin0, has_t, u0):
    """Fill the state array with the model at rest in static equilibrium (see :func:`init_state`).

    Parameters
    ----------
    a : ndarray
        State array of length NS, overwritten.
    parr : ndarray
        Kernel parameter vector (P_* slots).
    lp : ndarray
        Law table (:func:`law_pwl` layout).
    t0 : float
        Start time [s].
    x0 : float
        Start displacement [m].
    tin0 : float
        Start temperature [K] when ``has_t``.
    has_t : bool
        Whether a temperature input is given.
    u0 : float
        The commanded control input at the start (A or V; 0 without one).
    """
    st_to_array(init_state(ptuple(parr), lp, t0, x0, tin0, has_t, u0), a)


@njit(cache=True, error_model="numpy")
def step_kernel(a, parr, lp, dt, x1, tin1, has_t, u1):
    """One co-simulation step on the state array ``a`` (see S_* layout), the commanded control
    input moving linearly to ``u1`` (0 without one)."""
    st = st_from_array(a)
    fn, st = advance(st, ptuple(parr), lp, st[S_T] + dt, x1, tin1, has_t, u1)
    st_to_array(st, a)
    return fn
