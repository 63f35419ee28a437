"""The layout of the compiled kernel's parameter and state vectors (models/kernel.py): plain
constants, importable without loading numba (the exporters and the CLI need them, not the
kernel)."""
from __future__ import annotations

# ---- layout of the parameter vector p -------------------------------------------------------
P_KT, P_KC, P_PLAY, P_MASS, P_KPAR, P_FPAR, P_LAW, P_FC, P_VEPS = range(9)
P_FSD, P_TOPEN, P_FSDR, P_TAUV, P_VREV = range(9, 14)
P_POS, P_XH, P_POSR, P_XW = range(14, 18)
P_KAPPA, P_TREF, P_THM, P_CTH, P_GTH, P_TAMB = range(18, 24)
P_HINV, P_RIGID = 24, 25  # P_HINV: 1 / largest internal sub-step [1/s]
P_FCC = 26  # friction level in compression (P_FC: in rebound), N
P_FRAMP = 27  # 1: friction rises linearly up to v_eps, then stays (0: the sigmoid table)
P_TAUL = 28  # time constant of the main valve's lag (valve_lag), s; 0 = no lag
# Bouc-Wen hysteresis (bouc_wen, rigid models only): 1 when present, its stiffness k [N/m],
# the share alpha [-] of the elastic path, A [-], beta [1/m^n], gamma / beta [-], the exponent n
P_BW, P_BWK, P_BWAL, P_BWA, P_BWB, P_BWG, P_BWN = range(29, 36)
# 1 / largest piston stroke per internal sub-step [1/m] (the position by-pass: its opening is a
# function of the piston position, so it is resolved in stroke, not in time); 0 = none
P_DXINV = 36
# 1 / largest internal sub-step [1/s] while the FSD valve is settled (its opening within
# FSD_SETTLED of its target, no event in the interval); 0 = none of its own (the default:
# the exact scheme needs none); P_HINV everywhere: the old fixed sub-step (for checks)
P_HSET = 37
# Spencer's modified Bouc-Wen MR damper (spencer, rigid models only): 1 when present, alpha
# [N/m], c0 [N s/m], k0 [N/m], c1 [N s/m], A [-], gamma [1/m^n] (the |w'| term), beta / gamma
# [-] (the w' term), the exponent n; the internal displacement y is kept in S_XD, z in S_Z
P_SP, P_SPAL, P_SPC0, P_SPK0, P_SPC1, P_SPA, P_SPG, P_SPBR, P_SPN = range(38, 47)
# ... its input: alpha, c0 and c1 are affine in the filtered control input u (Spencer et al.
# 1997): alpha = P_SPAL + P_SPALB u, c0 = P_SPC0 + P_SPC0B u, c1 = P_SPC1 + P_SPC1B u (per
# unit of the input, A or V), and u' = -eta (u - v) with eta = P_SPETA [1/s] (0: no filter,
# u = v), v the commanded input (linear between samples)
P_SPALB, P_SPC0B, P_SPC1B, P_SPETA = range(47, 51)
# LuGre friction through a free play (lugre, rigid models only): 1 when present, the bristle
# stiffness sigma0 [N/m], the Coulomb level F_c [N], the breakaway level F_s [N], the Stribeck
# velocity v_s [m/s] and the half-width of the free play [m] between the rod and the slider;
# the bristle deflection is kept in S_Z, the gap in S_LGE, the side in contact in S_LGC
P_LG, P_LGS0, P_LGFC, P_LGFS, P_LGVS, P_LGB = range(51, 57)
# ... its levels in compression (lugre_asymmetry): 1 when they differ, F_c and F_s [N] of
# the slider's motion backwards (P_LGFC, P_LGFS: forwards)
P_LGAS, P_LGFCC, P_LGFSC = range(57, 60)
NP = 60

LAW_PWL, LAW_POWER, LAW_SMOOTH = 0, 1, 2

# ---- layout of the state vector ---------------------------------------------------------------
(S_T, S_X, S_TPREV, S_XPREV, S_XD, S_VD, S_G, S_Q, S_SF, S_DIR, S_SP, S_TEMP, S_TIN, S_F,
 S_N, S_DV, S_EE, S_EL, S_CL, S_Z, S_U, S_UIN, S_LGE, S_LGC) = range(24)
NS = 24
# S_G, S_EE, S_EL: in the exact (massless) scheme, the key b / h of the last law piece and its
# exp(-K h / b) and K / b, reused while the piece and the step stay the same
# S_CL: the lagged secant coefficient of the law (valve_lag), N s/m
# S_Z: the Bouc-Wen hysteretic displacement z [m] (bouc_wen)
# S_U: the filtered control input u (A or V; Spencer's model), S_UIN: the commanded input v at
# the state's time (the ramp to the next sample starts there)
# S_LGE: the LuGre slider's gap coordinate e = x - s in [-play, play] [m]; S_LGC: the side in
# contact (+1: the rod pushes the slider forward, -1: backward, 0: in the gap)

# columns of the optional state record returned by simulate_kernel
REC_XD, REC_VD, REC_SF, REC_SP, REC_T, REC_Q, REC_Z, REC_U = range(8)
NREC = 8
