"""A check, not part of the package: coach-003 with the laterally flexible track of seed 003
(table A3) under each wheelset, to see whether the rigid track of dampfit's model explains
its shortfall against the seed with yaw dampers (docs/vehicle.md).  Written independently of
dampfit.vehicle.assembly.system_matrix (it borrows only the suspension matrices and the
wheel-rail terms): per wheelset a rail mass (2 x 60 kg) on a sleeper (500 kg), rail-sleeper
43 MN/m and 240 kN s/m per rail, sleeper-ground 37 MN/m and 240 kN s/m; the creep and
gravitational forces act on the wheelset's displacement relative to its rail, and back on
the rail; the Maxwell yaw dampers as internal states.  Run: python docs/checks/flexible_track.py

Printed on 2026-12-17: rigid 61.5 / 87.9 m/s (dampfit's figures), flexible 63.0 / 86.5 m/s
(none / linear 200 kN s/m + 30 MN/m): +2.3 % and -1.6 %, not the cause."""
import numpy as np
from dampfit.vehicle import hunting as H
from dampfit.vehicle.model import load_vehicle

def A_of(veh, V, c, ks, track, two_rails_ground=False):
    M14, K14, C14 = H.mck(veh)
    nt = 8 if track else 0
    n = 14 + nt
    M = np.zeros((n, n)); K = np.zeros((n, n)); C = np.zeros((n, n))
    M[:14, :14] = M14; K[:14, :14] = K14; C[:14, :14] = C14
    ct = veh.contact()
    Kw, Cw = H.wheelset_terms(veh, V, ct)
    kg = (2 if two_rails_ground else 1)
    for i in range(4):
        # relative coordinates: [y_w - y_r, psi_w]
        T = np.zeros((2, n)); T[0, H.iyw(i)] = 1.0; T[1, H.ipw(i)] = 1.0
        if track:
            ir, is_ = 14 + 2 * i, 15 + 2 * i
            T[0, ir] = -1.0
            M[ir, ir] = 120.0; M[is_, is_] = 500.0
            g = np.zeros(n); g[ir] = 1; g[is_] = -1
            K += 2 * 43e6 * np.outer(g, g); C += 2 * 240e3 * np.outer(g, g)
            g = np.zeros(n); g[is_] = 1
            K += kg * 37e6 * np.outer(g, g); C += kg * 240e3 * np.outer(g, g)
        # forces on the wheelset: -Kw [yrel, psi] ; on the rail: the reaction (+F_y)
        # generalized: virtual work F . delta(q): F_y acts on y_w and -F_y on y_r -> T^T
        K += T.T @ Kw @ T
        C += T.T @ Cw @ T
    nth = 2 if (c and ks) else 0
    N = 2 * n + nth
    A = np.zeros((N, N))
    A[:n, n:2 * n] = np.eye(n)
    Minv = np.linalg.inv(M)
    if c:
        s = veh.n_dampers * veh.dy ** 2
        for j in range(2):
            g = np.zeros(n); g[H.ipb(j)], g[H.IPC] = 1.0, -1.0
            if ks:
                k_r, c_r = s * ks, s * c
                K = K + k_r * np.outer(g, g)
                A[n:2 * n, 2 * n + j] = Minv @ (k_r * g)
                A[2 * n + j, :n] = (k_r / c_r) * g
                A[2 * n + j, 2 * n + j] = -k_r / c_r
            else:
                C = C + s * c * np.outer(g, g)
    A[n:2 * n, :n] = -Minv @ K
    A[n:2 * n, n:2 * n] = -Minv @ C
    return A

def maxre(A):
    lam = np.linalg.eigvals(A)
    lam = lam[lam.imag > 1e-6]
    return lam.real.max(), lam[np.argmax(lam.real)].imag / 2 / np.pi

def vcrit(veh, c, ks, track, **kw):
    sp = np.arange(20, 250, 1.0)
    prev = None
    for V in sp:
        r, f = maxre(A_of(veh, V, c, ks, track, **kw))
        if r > 0:
            lo, hi = V - 1, V
            for _ in range(30):
                mid = 0.5 * (lo + hi)
                if maxre(A_of(veh, mid, c, ks, track, **kw))[0] > 0: hi = mid
                else: lo = mid
            return hi, maxre(A_of(veh, hi, c, ks, track, **kw))[1]
    return None, None

veh = load_vehicle("coach-003")
for track in (False, True):
    for c, ks in ((0, 0), (200e3, 30e6)):
        print("track" if track else "rigid", c, ks, vcrit(veh, c, ks, track))
print("two-rail ground", vcrit(veh, 0, 0, True, two_rails_ground=True), vcrit(veh, 200e3, 30e6, True, two_rails_ground=True))
