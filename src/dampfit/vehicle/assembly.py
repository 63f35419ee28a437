r"""The linear vehicle's layout and matrices: the 14 degrees of freedom and their indices, the
suspension elements, the mass, damping and stiffness matrices, the wheel/rail terms of each
wheelset, and the first-order system with the yaw dampers' own states
(:func:`system_matrix`).  The equations are in :mod:`dampfit.vehicle.hunting`, which analyses
this system (stability, critical speed, sensitivities); :mod:`~dampfit.vehicle.nonlinear`,
:mod:`~dampfit.vehicle.steady`, :mod:`~dampfit.vehicle.transient` and
:mod:`~dampfit.vehicle.ride` build on the same layout.
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from dampfit.vehicle.contact import Contact, VehicleError
from dampfit.vehicle.model import Vehicle, YawDamper, memo

# ---------------------------------------------------------------------------------------------
# the linear model
# ---------------------------------------------------------------------------------------------
NQ = 14  # y_c, psi_c, (y_b, psi_b) x 2, y_w x 4, psi_w x 4
IYC, IPC = 0, 1


def iyb(j: int) -> int:
    """Index of the lateral displacement of bogie frame j in the state q.

    Parameters
    ----------
    j : int
        Bogie number (0 front, 1 rear).

    Returns
    -------
    int
    """
    return 2 + 2 * j


def ipb(j: int) -> int:
    """Index of the yaw of bogie frame j in the state q.

    Parameters
    ----------
    j : int
        Bogie number (0 front, 1 rear).

    Returns
    -------
    int
    """
    return 3 + 2 * j


def iyw(i: int) -> int:
    """Index of the lateral displacement of wheelset i in the state q.

    Parameters
    ----------
    i : int
        Wheelset number (0-3 from the front).

    Returns
    -------
    int
    """
    return 6 + i


def ipw(i: int) -> int:
    """Index of the yaw of wheelset i in the state q.

    Parameters
    ----------
    i : int
        Wheelset number (0-3 from the front).

    Returns
    -------
    int
    """
    return 10 + i


def suspension_terms(veh: Vehicle):
    """The suspension's elements: (g, k, c, x_p, L, kind), see :func:`suspension_elements`
    and :func:`suspension_layout`.

    Parameters
    ----------
    veh : Vehicle

    Yields
    ------
    tuple
        ``(g, k, c, x_p, L, kind)``: the element's direction in q, its stiffness and damping,
        its positions along the body and its kind (lateral, yaw).
    """
    for j, lj in enumerate((veh.lc, -veh.lc)):
        g = np.zeros(NQ)
        g[iyb(j)], g[IYC], g[IPC] = 1.0, -1.0, -lj
        yield g, 2 * veh.k2y, 2 * veh.c2y, 0.0, lj, "lateral"
        g = np.zeros(NQ)
        g[ipb(j)], g[IPC] = 1.0, -1.0
        yield g, 2 * veh.k2x * veh.d2 ** 2, 0.0, 0.0, lj, "yaw"
        for w, aw in enumerate((veh.a, -veh.a)):
            i = 2 * j + w
            g = np.zeros(NQ)
            g[iyw(i)], g[iyb(j)], g[ipb(j)] = 1.0, -1.0, -aw
            yield g, 2 * veh.k1y, 0.0, lj, aw, "lateral"
            g = np.zeros(NQ)
            g[ipw(i)], g[ipb(j)] = 1.0, -1.0
            yield g, 2 * veh.k1x * veh.d1 ** 2, 0.0, lj, aw, "yaw"


def suspension_elements(veh: Vehicle) -> list[tuple[np.ndarray, float, float, float]]:
    """The primary and secondary suspension as elements (g, k, c, e_k): the element's
    deformation e = g . q + e_k kappa [m or rad] on curved track of curvature kappa [1/m]
    (positive to the left), stiffness k and damping c [N/m, N s/m; per rad in yaw].

    A lateral element at the centre of a body a longitudinal distance L ahead of the body it
    hangs from (a bogie L = +-l from the carbody, a wheelset L = +-a from its frame) deforms
    by y_2 - y_1 - L psi_1 + kappa L^2 / 2 (the track curves away from the leading body's axis
    by kappa L^2 / 2 over L), a yaw element by psi_2 - psi_1 + kappa L (the local tangents
    differ by kappa L); y and psi are relative to the local track.  On straight track
    (kappa = 0) these are the matrices of :func:`mck`.

    Parameters
    ----------
    veh : Vehicle
        The vehicle.

    Returns
    -------
    list of tuple
        (g, k, c, e_k) per element: g the coordinate vector (14), k and c, e_k [m^2 or m]
        the deformation per unit curvature.
    """
    return [(g, k, c, 0.5 * L * L if kind == "lateral" else L)
            for g, k, c, _xp, L, kind in suspension_terms(veh)]


def suspension_layout(veh: Vehicle) -> list[tuple[float, float, str]]:
    """Where each element of :func:`suspension_elements` sits (same order): the
    longitudinal position x_p [m] of the body it hangs from (relative to the carbody's
    centre), the distance L [m] to the body it carries, and ``"lateral"`` or ``"yaw"``; its
    deformation on a track of varying curvature is g . q + D with D = Y(s_p + L) - Y(s_p) -
    theta(s_p) L (lateral) or theta(s_p + L) - theta(s_p) (yaw), theta the track's heading and
    Y its lateral position (for a constant curvature kappa L^2 / 2 and kappa L, the e_k).

    Parameters
    ----------
    veh : Vehicle
        The vehicle.

    Returns
    -------
    list of tuple
        (x_p, L, kind) per element.
    """
    return [(xp, L, kind) for _g, _k, _c, xp, L, kind in suspension_terms(veh)]


def mck(veh: Vehicle):
    """Mass matrix, and the speed-independent stiffness and damping of the suspension (made
    once per vehicle, read-only).

    Parameters
    ----------
    veh : Vehicle

    Returns
    -------
    tuple of numpy.ndarray
        ``(M, K, C)``, each (14, 14), SI.
    """
    return memo(veh, "mck", lambda: _make_mck(veh))


def _make_mck(veh: Vehicle):
    M = np.diag([veh.m_c, veh.I_c, veh.m_b, veh.I_b, veh.m_b, veh.I_b] + [veh.m_w] * 4 +
                [veh.I_w] * 4)
    K = np.zeros((NQ, NQ))
    C = np.zeros((NQ, NQ))
    for g, k, c, _ in suspension_elements(veh):
        K += k * np.outer(g, g)
        if c:
            C += c * np.outer(g, g)
    for a in (M, K, C):
        a.setflags(write=False)
    return M, K, C


def wheelset_terms(veh: Vehicle, V: float, ct: Contact) -> tuple[np.ndarray, np.ndarray]:
    r"""The wheel-rail forces on one wheelset, q = [y, psi], as stiffness and damping (F = -K q - C q').

    Kalker's linear creep with spin (F_y = -f22 xi_y - f23 phi, M_z = f23 xi_y - f33 phi per
    wheel; Kalker 1967), the creepages of the two wheels xi_x = -+(b psi'/V + lambda y / r0),
    xi_y = y'/V - psi, phi_L,R = psi'/V -+ eps_s y / r0, and the gravitational stiffness of the
    wheel loads' lateral components:

    .. math::

        F_y = -2 f_{22} (\dot y / V - \psi) - 2 f_{23} (\dot\psi / V - \varepsilon_s y / r_0)
              - W \varepsilon_g y

        M_z = -2 f_{11} b\,(b \dot\psi / V + \lambda y / r_0) + 2 f_{23} (\dot y / V - \psi)

    (Garg & Dukkipati, Dynamics of Railway Vehicle Systems 1984; Wickens, Fundamentals of Rail
    Vehicle Dynamics 2003).  Left out: f33 (Kalker's table as published in CONTACT has no C33;
    its moment is O((ab)/b^2) of the f11 b^2 term), the roll-rate creepage (Garg & Dukkipati's
    (1 + sigma)), the gravitational yaw stiffness W b delta0 psi (1e-4 of the primary yaw
    stiffness here) and the load transfer between the wheels (delta0 / (b eps_g), 2 % for the
    preset).

    Parameters
    ----------
    veh : Vehicle
        The vehicle (b, r0 and the conicity lambda).
    V : float
        Speed [m/s], positive.
    ct : Contact
        The creep coefficients f11, f22 [N], f23 [N m], eps_g, eps_s [1/m] and W [N].

    Returns
    -------
    K : ndarray, shape (2, 2)
        Stiffness on (y, psi) [N/m, N/rad; N m/m, N m/rad].
    C : ndarray, shape (2, 2)
        Damping on (y', psi') [N s/m ...], each term proportional to 1/V.
    """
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
        iy, ip = iyw(i), ipw(i)
        for (r, c), (a, b) in zip(((iy, iy), (iy, ip), (ip, iy), (ip, ip)),
                                  ((0, 0), (0, 1), (1, 0), (1, 1))):
            K[r, c] += Kw[a, b]
            C[r, c] += Cw[a, b]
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
    r"""The first-order system x' = A x of the 14-DOF vehicle at speed V.

    x = [q, q', theta_1, theta_2], q the 14 coordinates (carbody y, psi; each bogie frame y,
    psi; the four wheelsets' y, then their psi), theta the Maxwell dampers' internal yaw states
    (present when the card has a series stiffness).  Per bogie, with dpsi = psi_bogie -
    psi_body, k_r = n d_y^2 k_s, c_r = n d_y^2 c_eq and k_p,r = n d_y^2 k_par (the card's
    stiffness at the piston node: oil stiffness k_c of the equivalent-parameter model, gas
    spring), as the kernel has it:

    .. math:: T = k_r (\Delta\psi - \theta) = c_r \dot\theta + k_{p,r}\,\theta

    T the yaw moment on the frame (minus on the body).  A rigid card (no series spring) is
    T = c_r dpsi' + k_p,r dpsi: its parallel stiffness acts across the whole damper.

    Parameters
    ----------
    veh : Vehicle
        The vehicle.
    V : float
        Speed [m/s].
    damper : YawDamper or None
        The yaw damper; ``None``: none fitted.
    c_eq : float, optional
        The damper's linearised damping [N s/m]; default its slope at rest ``c0``.
    creep : Contact or tuple, optional
        The contact; a tuple ``(f11, f22[, f23])`` replaces the vehicle's creep coefficients
        (f23 0 when not given); default :meth:`Vehicle.contact`.
    k_eq : float, optional
        The series stiffness as linearised (free play) [N/m]; default the card's k_s.

    Returns
    -------
    ndarray, shape (28, 28) or (30, 30)
        A [1/s and 1/s^2 blocks]; 30 with the two Maxwell states.

    Raises
    ------
    VehicleError
        A Maxwell damper whose linearised damping is not positive.
    """
    M, K, C = mck(veh)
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
            g[ipb(j)], g[IPC] = 1.0, -1.0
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



def wheelset_matrix(veh: Vehicle, V: float, k_y: float = 0.0, k_psi: float = 0.0,
                    contact: Contact | None = None) -> np.ndarray:
    """One wheelset on the track, held to a frame running straight at V.

    The wheel-rail terms are those of :func:`wheelset_terms` (the same the 14-DOF model uses),
    the suspension a lateral stiffness k_y and a yaw stiffness k_psi.

    Parameters
    ----------
    veh : Vehicle
        The vehicle (wheelset mass and yaw inertia, contact).
    V : float
        Speed [m/s].
    k_y : float
        Lateral stiffness to the frame [N/m].
    k_psi : float
        Yaw stiffness to the frame [N m/rad].
    contact : Contact, optional
        The contact; default the vehicle's.

    Returns
    -------
    ndarray, shape (4, 4)
        A of x' = A x, x = [y, psi, y', psi'].
    """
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
    """A single wheelset on the track without suspension: x = [y, psi, y', psi'].

    At low speed, where the creep forces (growing as 1/V) outweigh the gravitational stiffness,
    its motion is Klingel's kinematic oscillation of wavelength 2 pi sqrt(b r0 / lambda)
    (:func:`klingel_wavelength`).

    Parameters
    ----------
    veh : Vehicle
        The vehicle.
    V : float
        Speed [m/s].

    Returns
    -------
    ndarray, shape (4, 4)
        A of x' = A x.
    """
    return wheelset_matrix(veh, V)


