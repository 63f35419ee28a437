/* dampfit damper kernel in C: a line-by-line port of models/kernel.py (the numba kernel).
 * Same parameter vector p[NP] and law table lp[], same state vector, same arithmetic, so that
 * an FMU built on it reproduces `dampfit simulate` sample for sample.  See models/kernel.py for
 * the equations (series spring, piston node with optional mass, dashpot law scaled by the
 * valve and thermal states; massless models integrated exactly piece by piece, with a mass
 * implicit trapezoidal sub-steps solved by safeguarded Newton).  The friction table DF_FU,
 * DF_FG, DF_FS (DF_NF points, models/laws.FRICTION_U) is defined by the generated model.c. */
#ifndef DAMPFIT_KERNEL_H
#define DAMPFIT_KERNEL_H
#include <math.h>

enum { P_KT, P_KC, P_PLAY, P_MASS, P_KPAR, P_FPAR, P_LAW, P_FC, P_VEPS,
       P_FSD, P_TOPEN, P_FSDR, P_TAUV, P_VREV,
       P_POS, P_XH, P_POSR, P_XW,
       P_KAPPA, P_TREF, P_THM, P_CTH, P_GTH, P_TAMB,
       P_HINV, P_RIGID, P_FCC, P_FRAMP, P_TAUL,
       P_BW, P_BWK, P_BWAL, P_BWA, P_BWB, P_BWG, P_BWN, P_DXINV, P_HSET,
       P_SP, P_SPAL, P_SPC0, P_SPK0, P_SPC1, P_SPA, P_SPG, P_SPBR, P_SPN,
       P_SPALB, P_SPC0B, P_SPC1B, P_SPETA,
       P_LG, P_LGS0, P_LGFC, P_LGFS, P_LGVS, P_LGB, P_LGAS, P_LGFCC, P_LGFSC, NP };

enum { S_T, S_X, S_TPREV, S_XPREV, S_XD, S_VD, S_G, S_Q, S_SF, S_DIR, S_SP, S_TEMP, S_TIN,
       S_F, S_N, S_DV, S_EE, S_EL, S_CL, S_Z, S_U, S_UIN, S_LGE, S_LGC, NS };

/* kernel.MAX_PIECES: a safety bound on the piece walks, never reached by a monotone law */
#define DF_MAX_PIECES (1L << 22)
/* kernel.STALL_EVENTS */
#define DF_STALL_EVENTS 16
/* kernel.FSD_SETTLED */
#define DF_FSD_SETTLED 1e-6
/* kernel.FSD_ZERO */
#define DF_FSD_ZERO 1e-3

typedef struct { double f, s, lo, hi; } df_law_t;

static df_law_t df_law_pwl(double v, const double *lp) {
    df_law_t r;
    int n = (int)lp[0];
    if (v <= lp[1]) {
        r.s = lp[1 + 2 * n]; r.f = lp[1 + n] + r.s * (v - lp[1]); r.lo = -INFINITY; r.hi = lp[1];
        return r;
    }
    if (v >= lp[n]) {
        r.s = lp[2 + 2 * n]; r.f = lp[2 * n] + r.s * (v - lp[n]); r.lo = lp[n]; r.hi = INFINITY;
        return r;
    }
    int lo = 1, hi = n;
    while (hi - lo > 1) {
        int mid = (lo + hi) >> 1;
        if (lp[mid] <= v) lo = mid; else hi = mid;
    }
    r.s = lp[2 * n + 2 + lo];
    r.f = lp[lo + n] + r.s * (v - lp[lo]);
    r.lo = lp[lo]; r.hi = lp[hi];
    return r;
}

typedef struct { double f, s, lo, hi; } df_piece_t;

/* kernel.friction_piece: f_c g(v / v_eps) on its linear piece (side dirn at a breakpoint) */
static df_piece_t df_friction_piece(double v, int dirn, double fc, double fcc, double veps,
                                     double ramp) {
    df_piece_t r;
    if (fc == 0.0 && fcc == 0.0) { r.f = 0.0; r.s = 0.0; r.lo = -INFINITY; r.hi = INFINITY; return r; }
    double sg = 1.0, w = v, f, sl, lo, hi;
    int dn = dirn;
    if (w < 0.0 || (w == 0.0 && dirn < 0)) { sg = -1.0; w = -w; dn = -dirn; }
    if (ramp > 0.0) {
        if (w < veps || (w == veps && dn < 0)) { f = w / veps; sl = 1.0; lo = 0.0; hi = veps; }
        else { f = 1.0; sl = 0.0; lo = veps; hi = INFINITY; }
        if (sg > 0.0) { r.f = fc * f; r.s = fc / veps * sl; r.lo = lo; r.hi = hi; }
        else { r.f = -fcc * f; r.s = fcc / veps * sl; r.lo = -hi; r.hi = -lo; }
        return r;
    }
    double top = DF_FU[DF_NF - 1] * veps;
    if (w >= top && !(w == top && dn < 0)) {
        f = DF_FG[DF_NF - 1]; sl = 0.0; lo = top; hi = INFINITY;
    } else {
        int lo_i = 0, hi_i = DF_NF - 1;
        while (hi_i - lo_i > 1) {
            int mid = (lo_i + hi_i) >> 1;
            double um = DF_FU[mid] * veps;
            if (um < w || (um == w && dn >= 0)) lo_i = mid; else hi_i = mid;
        }
        sl = DF_FS[lo_i];
        lo = DF_FU[lo_i] * veps; hi = DF_FU[hi_i] * veps;
        f = DF_FG[lo_i] + sl * (w - lo) / veps;
    }
    if (sg > 0.0) { r.f = fc * f; r.s = fc / veps * sl; r.lo = lo; r.hi = hi; }
    else { r.f = -fcc * f; r.s = fcc / veps * sl; r.lo = -hi; r.hi = -lo; }
    return r;
}

static void df_friction(double v, double fc, double fcc, double veps, double ramp, double *f,
                        double *df) {
    df_piece_t r = df_friction_piece(v, 1, fc, fcc, veps, ramp);
    *f = r.f; *df = r.s;
}

/* kernel.law_piece */
static df_piece_t df_law_piece(double v, int dirn, const double *lp) {
    df_piece_t r;
    int n = (int)lp[0];
    if (v < lp[1] || (v == lp[1] && dirn < 0)) {
        r.s = lp[1 + 2 * n]; r.f = lp[1 + n] + r.s * (v - lp[1]); r.lo = -INFINITY; r.hi = lp[1];
        return r;
    }
    if (v > lp[n] || (v == lp[n] && dirn >= 0)) {
        r.s = lp[2 + 2 * n]; r.f = lp[2 * n] + r.s * (v - lp[n]); r.lo = lp[n]; r.hi = INFINITY;
        return r;
    }
    int lo = 1, hi = n;
    while (hi - lo > 1) {
        int mid = (lo + hi) >> 1;
        if (lp[mid] < v || (lp[mid] == v && dirn >= 0)) lo = mid; else hi = mid;
    }
    r.s = lp[2 * n + 2 + lo];
    r.f = lp[lo + n] + r.s * (v - lp[lo]);
    r.lo = lp[lo]; r.hi = lp[hi];
    return r;
}

static double df_spring(double d, double kt, double kc, double play) {
    if (d > play) return kt * (d - play);
    if (d < -play) return kc * (d + play);
    return 0.0;
}

static double df_pos_opening(double xd, double xh, double xw) {
    double u = (fabs(xd) - xh) / xw + 0.5;
    if (u <= 0.0) return 0.0;
    if (u >= 1.0) return 1.0;
    return u * u * (3.0 - 2.0 * u);
}

typedef struct { double r, d, g, fv, dg, dfv, vlo, vhi; } df_rd_t;

static df_rd_t df_rd(double v, double m, double h, double hh, double v0, double g0, double xd0,
                     double xa, const double *p, const double *lp, double scale) {
    df_rd_t o;
    double c0 = xa - xd0 - 0.5 * h * v0;
    double dlt = c0 - 0.5 * h * v;
    double play = p[P_PLAY];
    double s, ds, slo, shi;
    if (dlt > play) {
        s = p[P_KT] * (dlt - play); ds = p[P_KT]; slo = -INFINITY; shi = hh * (c0 - play);
    } else if (dlt < -play) {
        s = p[P_KC] * (dlt + play); ds = p[P_KC]; slo = hh * (c0 + play); shi = INFINITY;
    } else {
        s = 0.0; ds = 0.0; slo = hh * (c0 - play); shi = hh * (c0 + play);
    }
    df_law_t L = df_law_pwl(v, lp);
    double llo = L.lo, lhi = L.hi;
    df_piece_t Fr = df_friction_piece(v, 1, p[P_FC], p[P_FCC], p[P_VEPS], p[P_FRAMP]);
    double ff = Fr.f, dff = Fr.s;
    if (Fr.lo > llo) llo = Fr.lo;
    if (Fr.hi < lhi) lhi = Fr.hi;
    double xd = xd0 + 0.5 * h * (v0 + v);
    double fv = scale * L.f + ff;
    double dfv = scale * L.s + dff;
    double g = s - fv - p[P_KPAR] * xd - p[P_FPAR];
    double dg = -0.5 * h * ds - dfv - 0.5 * h * p[P_KPAR];
    o.vlo = llo > slo ? llo : slo;
    o.vhi = lhi < shi ? lhi : shi;
    o.g = g; o.fv = fv; o.dg = dg; o.dfv = dfv;
    if (m > 0.0) { o.r = m * (v - v0) - 0.5 * h * (g0 + g); o.d = m - 0.5 * h * dg; }
    else { o.r = -g; o.d = -dg; }
    return o;
}

static void df_solve(double vguess, double m, double h, double v0, double g0, double xd0,
                     double xa, const double *p, const double *lp, double scale,
                     double *vout, double *gout, double *fvout) {
    double rtol = (m == 0.0) ? 1e-9 : 1e-9 * h;
    double hh = 2.0 / h;
    double v = vguess, lo = -INFINITY, hi = INFINITY;
    df_rd_t R;
    for (int it = 0; it < 200; ++it) {
        R = df_rd(v, m, h, hh, v0, g0, xd0, xa, p, lp, scale);
        if (fabs(R.r) <= rtol) { *vout = v; *gout = R.g; *fvout = R.fv; return; }
        double vn = v - R.r / R.d;
        if (R.vlo <= vn && vn <= R.vhi) {
            *vout = vn; *gout = R.g + R.dg * (vn - v); *fvout = R.fv + R.dfv * (vn - v); return;
        }
        if (R.r > 0.0) { if (v < hi) hi = v; }
        else { if (v > lo) lo = v; }
        if (fabs(vn - v) <= 1e-15 + 1e-13 * fabs(v)) {
            R = df_rd(vn, m, h, hh, v0, g0, xd0, xa, p, lp, scale);
            *vout = vn; *gout = R.g; *fvout = R.fv; return;
        }
        if ((vn <= lo || vn >= hi) && lo > -INFINITY && hi < INFINITY) vn = 0.5 * (lo + hi);
        v = vn;
    }
    *vout = v; *gout = R.g; *fvout = R.fv;
}


/* ---- exact integration of the massless models (kernel._fv_piece ... _exact_events) ---- */
typedef struct { double a, b, lo, hi; } df_lin_t;

static df_lin_t df_fv_piece(double v, int dirn, double sc, const double *p, const double *lp) {
    df_piece_t L = df_law_piece(v, dirn, lp);
    df_piece_t F = df_friction_piece(v, dirn, p[P_FC], p[P_FCC], p[P_VEPS], p[P_FRAMP]);
    df_lin_t r;
    r.lo = L.lo; r.hi = L.hi;
    if (F.lo > r.lo) r.lo = F.lo;
    if (F.hi < r.hi) r.hi = F.hi;
    r.b = sc * L.s + F.s;
    r.a = sc * L.f + F.f - r.b * v;
    return r;
}

static double df_invert(double F, double v, double sc, const double *p, const double *lp,
                        df_lin_t *out) {
    df_lin_t P = df_fv_piece(v, 1, sc, p, lp);
    for (long it = 0; it < DF_MAX_PIECES; ++it) {
        double f = P.a + P.b * v;
        if (f < F) {
            if (P.b > 0.0) {
                double vn = (F - P.a) / P.b;
                if (vn <= P.hi) { *out = P; return vn; }
            }
            if (P.hi == INFINITY) { *out = P; return v; }
            v = P.hi;
            P = df_fv_piece(v, 1, sc, p, lp);
        } else if (f > F) {
            if (v == P.lo) {
                P = df_fv_piece(v, -1, sc, p, lp);
                if (P.a + P.b * v <= F) { *out = P; return v; }
            }
            if (P.b > 0.0) {
                double vn = (F - P.a) / P.b;
                if (vn >= P.lo) { *out = P; return vn; }
            }
            if (P.lo == -INFINITY) { *out = P; return v; }
            v = P.lo;
            P = df_fv_piece(v, -1, sc, p, lp);
        } else { *out = P; return v; }
    }
    *out = P;
    return v;
}

typedef struct { double k, dl, lo, hi; } df_spr_t;

static df_spr_t df_spring_piece(double d, int dird, const double *p) {
    df_spr_t r;
    double kt = p[P_KT], kc = p[P_KC], play = p[P_PLAY];
    if (kt == kc && play == 0.0) { r.k = kt; r.dl = 0.0; r.lo = -INFINITY; r.hi = INFINITY; }
    else if (d > play || (d == play && dird > 0)) { r.k = kt; r.dl = play; r.lo = play; r.hi = INFINITY; }
    else if (d < -play || (d == -play && dird < 0)) { r.k = kc; r.dl = -play; r.lo = -INFINITY; r.hi = -play; }
    else { r.k = 0.0; r.dl = 0.0; r.lo = -play; r.hi = play; }
    return r;
}

static void df_closed(double t, double A, double B, double C, double K, double b, double d0,
                      double *d, double *dd) {
    if (b > 0.0 && K > 0.0) {
        double iK = 1.0 / K, lam = K / b;
        double P2 = C * iK;
        double P1 = (B - 2.0 * b * P2) * iK;
        double P0 = (A - b * P1) * iK;
        double e = (d0 - P0) * exp(-lam * t);
        *d = P0 + (P1 + P2 * t) * t + e; *dd = P1 + 2.0 * P2 * t - lam * e;
        return;
    }
    if (b > 0.0) {
        *d = d0 + (A + (0.5 * B + C * t / 3.0) * t) * t / b; *dd = (A + (B + C * t) * t) / b;
        return;
    }
    if (K > 0.0) { *d = (A + (B + C * t) * t) / K; *dd = (B + 2.0 * C * t) / K; return; }
    *d = d0; *dd = 0.0;
}

static void df_range(double tend, double A, double B, double C, double K, double b, double d0,
                     double u0, double u1, int which, double *rlo, double *rhi) {
    double e_lo = 0.0, e_hi = 0.0, c0, c1, c2;
    if (b > 0.0 && K > 0.0) {
        double iK = 1.0 / K, lam = K / b;
        double P2 = C * iK;
        double P1 = (B - 2.0 * b * P2) * iK;
        double P0 = (A - b * P1) * iK, g;
        if (which == 0) { c0 = P0; c1 = P1; c2 = P2; g = d0 - P0; }
        else { c0 = u0 - P1; c1 = u1 - 2.0 * P2; c2 = 0.0; g = lam * (d0 - P0); }
        double ge = g * exp(-lam * tend);
        e_lo = g < ge ? g : ge;
        e_hi = g > ge ? g : ge;
    } else if (b > 0.0) {
        if (which == 0) { c0 = d0; c1 = A / b; c2 = 0.5 * B / b; }
        else { c0 = u0 - A / b; c1 = u1 - B / b; c2 = 0.0; }
    } else if (K > 0.0) {
        if (which == 0) { c0 = A / K; c1 = B / K; c2 = C / K; }
        else { c0 = u0 - B / K; c1 = u1 - 2.0 * C / K; c2 = 0.0; }
    } else {
        if (which == 0) { c0 = d0; c1 = 0.0; c2 = 0.0; }
        else { c0 = u0; c1 = u1; c2 = 0.0; }
    }
    double y0 = c0, y1 = c0 + (c1 + c2 * tend) * tend;
    double lo = y0 < y1 ? y0 : y1, hi = y0 > y1 ? y0 : y1;
    if (c2 != 0.0) {
        double tv = -c1 / (2.0 * c2);
        if (0.0 < tv && tv < tend) {
            double yv = c0 + (c1 + c2 * tv) * tv;
            if (yv < lo) lo = yv;
            if (yv > hi) hi = yv;
        }
    }
    *rlo = lo + e_lo; *rhi = hi + e_hi;
}

static double df_val(double t, double A, double B, double C, double K, double b, double d0,
                     double u0, double u1, int which) {
    double dd, ddd;
    df_closed(t, A, B, C, K, b, d0, &dd, &ddd);
    return which == 0 ? dd : u0 + u1 * t - ddd;
}

static double df_exit_time(double tend, double A, double B, double C, double K, double b,
                           double d0, double u0, double u1, double lo, double hi, int which) {
    double rlo, rhi;
    df_range(tend, A, B, C, K, b, d0, u0, u1, which, &rlo, &rhi);
    double y0 = df_val(0.0, A, B, C, K, b, d0, u0, u1, which);
    double ye = df_val(tend, A, B, C, K, b, d0, u0, u1, which), tout = tend;
    double tol = 1e-12 * (fabs(y0) + fabs(ye) + (lo > -INFINITY ? fabs(lo) : 0.0)
                          + (hi < INFINITY ? fabs(hi) : 0.0)) + 1e-300;
    lo -= tol;
    hi += tol;
    if (lo <= rlo && rhi <= hi) return INFINITY;
    if (lo <= ye && ye <= hi) {
        tout = -1.0;
        if (b > 0.0 && K > 0.0) {
            double tt = 1e-3 * b / K;
            while (tt < tend) {
                double y = df_val(tt, A, B, C, K, b, d0, u0, u1, which);
                if (y < lo || y > hi) { tout = tt; break; }
                tt *= 2.0;
            }
        }
        if (tout < 0.0) {
            for (int j = 1; j < 32; ++j) {
                double tt = tend * j / 32.0;
                double y = df_val(tt, A, B, C, K, b, d0, u0, u1, which);
                if (y < lo || y > hi) { tout = tt; break; }
            }
        }
        if (tout < 0.0) return INFINITY;
    }
    double yo = df_val(tout, A, B, C, K, b, d0, u0, u1, which);
    double bound = yo > hi ? hi - tol : lo + tol;
    double t_in = 0.0, f_in = y0 - bound;
    double t_out = tout, f_out = yo - bound;
    int side = 0;
    for (int i = 0; i < 100; ++i) {
        if (t_out - t_in <= 1e-15 * (1.0 + t_out)) break;
        double tm;
        if (f_out != f_in) tm = t_out - f_out * (t_out - t_in) / (f_out - f_in);
        else tm = 0.5 * (t_in + t_out);
        if (!(t_in < tm && tm < t_out)) tm = 0.5 * (t_in + t_out);
        double fm = df_val(tm, A, B, C, K, b, d0, u0, u1, which) - bound;
        int outside = yo > hi ? fm > 0.0 : fm < 0.0;
        if (outside) { t_out = tm; f_out = fm; if (side == -1) f_in *= 0.5; side = -1; }
        else { t_in = tm; f_in = fm; if (side == 1) f_out *= 0.5; side = 1; }
        if (fm == 0.0) return tm;
    }
    return t_out;
}

static void df_exact_events(double h, double xs, double u0, double u1, double d, double v,
                            double sc, const double *p, const double *lp, df_spr_t S,
                            df_lin_t P, int dirv, int dird, double *dout, double *vout,
                            double *fvout) {
    double kpar = p[P_KPAR], fpar = p[P_FPAR], x = xs, tl = h;
    int stall = 0;
    for (long it = 0; it < DF_MAX_PIECES; ++it) {
        double K = S.k + kpar;
        double A = P.a + P.b * u0 + kpar * x + fpar + S.k * S.dl;
        double B = P.b * u1 + kpar * u0;
        double C = 0.5 * kpar * u1;
        double tv = df_exit_time(tl, A, B, C, K, P.b, d, u0, u1, P.lo, P.hi, 1);
        double td = INFINITY;
        if (S.lo > -INFINITY || S.hi < INFINITY)
            td = df_exit_time(tv == INFINITY ? tl : tv, A, B, C, K, P.b, d, u0, u1, S.lo, S.hi, 0);
        if (tv == INFINITY && td == INFINITY) {
            double d1, dd1;
            df_closed(tl, A, B, C, K, P.b, d, &d1, &dd1);
            d = d1;
            v = u0 + u1 * tl - dd1;
            break;
        }
        double te = td <= tv ? td : tv, dn, ddn;
        stall = te <= 1e-12 * h ? stall + 1 : 0;
        if (stall > DF_STALL_EVENTS) {  /* held on a boundary: the rest on this piece */
            double d1, dd1;
            df_closed(tl, A, B, C, K, P.b, d, &d1, &dd1);
            d = d1;
            v = u0 + u1 * tl - dd1;
            break;
        }
        df_closed(te, A, B, C, K, P.b, d, &dn, &ddn);
        double vn = u0 + u1 * te - ddn;
        if (td <= tv) {
            double db = dn >= S.hi ? S.hi : S.lo;
            dird = db == S.hi ? 1 : -1;
            d = db;
            S = df_spring_piece(d, dird, p);
            v = vn;
            if (td == tv) { v = vn >= P.hi ? P.hi : P.lo; dirv = v == P.hi ? 1 : -1; }
        } else {
            d = dn;
            v = vn >= P.hi ? P.hi : P.lo;
            dirv = v == P.hi ? 1 : -1;
        }
        x += (u0 + 0.5 * u1 * te) * te;
        u0 += u1 * te;
        tl -= te;
        P = df_fv_piece(v, dirv, sc, p, lp);
        if (tl <= 0.0) break;
    }
    *dout = d; *vout = v; *fvout = P.a + P.b * v;
}

/* kernel._exact_substep: returns the deflection, velocity, dissipative force; updates the
 * cached (key, exp, K/b) of the law piece */
static void df_exact_substep(double h, double xs, double u0, double u1, double d, double v,
                             double sc, const double *p, const double *lp, int inv, double ih,
                             double *ek, double *ee, double *el,
                             double *dout, double *vout, double *fvout) {
    double kpar = p[P_KPAR], fpar = p[P_FPAR];
    df_spr_t S = df_spring_piece(d, u0 - v >= 0.0 ? 1 : -1, p);
    df_lin_t P;
    int dirv;
    if (inv) {
        double Fd = S.k * (d - S.dl) - kpar * (xs - d) - fpar;
        v = df_invert(Fd, v, sc, p, lp, &P);
        dirv = S.k * (u0 - v) - kpar * v >= 0.0 ? 1 : -1;
        if ((v == P.lo && dirv < 0) || (v == P.hi && dirv > 0)) P = df_fv_piece(v, dirv, sc, p, lp);
    } else {
        dirv = S.k * (u0 - v) - kpar * v >= 0.0 ? 1 : -1;
        P = df_fv_piece(v, dirv, sc, p, lp);
    }
    int dird = u0 - v >= 0.0 ? 1 : -1;
    if ((d == S.lo && dird < 0) || (d == S.hi && dird > 0)) S = df_spring_piece(d, dird, p);
    double K = S.k + kpar;
    if (S.lo == -INFINITY && S.hi == INFINITY && P.b > 0.0 && K > 0.0) {
        double key = P.b * ih, e, lam;
        if (key == *ek) { e = *ee; lam = *el; }
        else { lam = K / P.b; e = exp(-lam * h); }
        double iK = 1.0 / K;
        double A = P.a + P.b * u0 + kpar * xs + fpar + S.k * S.dl;
        double B = P.b * u1 + kpar * u0;
        double P2 = 0.5 * kpar * u1 * iK;
        double P1 = (B - 2.0 * P.b * P2) * iK;
        double P0 = (A - P.b * P1) * iK;
        double g0 = lam * (d - P0);
        double al = u0 - P1, be = u1 - 2.0 * P2, ge = g0 * e;
        double v1 = al + be * h + ge;
        double lin1 = al + be * h;
        double wlo = (al < lin1 ? al : lin1) + (ge < g0 ? ge : g0);
        double whi = (al > lin1 ? al : lin1) + (ge > g0 ? ge : g0);
        if (P.lo <= wlo && whi <= P.hi) {
            *dout = P0 + (P1 + P2 * h) * h + (d - P0) * e; *vout = v1; *fvout = P.a + P.b * v1;
            *ek = key; *ee = e; *el = lam;
            return;
        }
    }
    df_exact_events(h, xs, u0, u1, d, v, sc, p, lp, S, P, dirv, dird, dout, vout, fvout);
    *ek = 0.0; *ee = 0.0; *el = 0.0;
}

/* kernel._LPU, secant, law_inverse, lag_target, _lag (valve lag) */
static const double DF_LPU[5] = {1.0, 0.0, 0.0, 1.0, 1.0};

static double df_secant(double v, const double *lp) {
    if (fabs(v) < 1e-9) return df_law_piece(0.0, v >= 0.0 ? 1 : -1, lp).s;
    return df_law_pwl(v, lp).f / v;
}

static double df_law_inverse(double F, double v, const double *lp) {
    df_piece_t r = df_law_piece(v, 1, lp);
    for (long i = 0; i < DF_MAX_PIECES; ++i) {
        if (r.s <= 0.0) return v;
        double w = v + (F - r.f) / r.s;
        if (w > r.hi) { v = r.hi; r = df_law_piece(v, 1, lp); }
        else if (w < r.lo) { v = r.lo; r = df_law_piece(v, -1, lp); }
        else return w;
    }
    return v;
}

static double df_lag_target(double F, double v, const double *lp) {
    double w = df_law_inverse(F, v, lp);
    if (fabs(w) < 1e-9) return df_secant(w, lp);
    return F / w;
}

static void df_lag(double c0, double tgt0, double tgt1, double h, double tau, double *c1,
                   double *cm) {
    double r = h / tau, em = -expm1(-r), e = 1.0 - em, w, u;
    if (r > 1e-3) { w = em / r; u = (1.0 - w) / r; }
    else {
        w = 1.0 - r * (0.5 - r * (1.0 / 6.0 - r / 24.0));
        u = 0.5 - r * (1.0 / 6.0 - r / 24.0);
    }
    double dT = tgt1 - tgt0;
    *c1 = tgt1 + (c0 - tgt0) * e - dT * w;
    *cm = 0.5 * (tgt0 + tgt1) + (c0 - tgt0) * w - dT * u;
}

/* kernel.bw_phi, bw_stage, bw_advance, bw_force: Bouc-Wen z advanced along the travel of x
 * by TR-BDF2 over DF_BW_SUBSTEPS parts (each stage a monotone scalar equation, safeguarded
 * Newton) */
#define DF_BW_SUBSTEPS 4

static void df_bw_phi(double z, double s, double A, double beta, double gamma, double n,
                      double *ph, double *dph) {
    double az = fabs(z);
    if (az == 0.0) { *ph = A; *dph = 0.0; return; }
    double sz = z > 0.0 ? 1.0 : -1.0;
    double c = beta * s * sz + gamma;
    if (n == 1.0) { *ph = A - c * az; *dph = -c * sz; return; }
    double azn1 = n == 2.0 ? az : pow(az, n - 1.0);
    *ph = A - c * azn1 * az;
    *dph = -c * n * azn1 * sz;
}

static double df_bw_stage(double a, double b, double s, double A, double beta, double gamma,
                          double n, double zguess) {
    double z = zguess, lo = -INFINITY, hi = INFINITY;
    for (int it = 0; it < 200; ++it) {
        double ph, dph;
        df_bw_phi(z, s, A, beta, gamma, n, &ph, &dph);
        double g = z - a - b * ph;
        if (g == 0.0) return z;
        if (g > 0.0) { if (z < hi) hi = z; }
        else if (z > lo) lo = z;
        double dg = 1.0 - b * dph;
        if (dg < 1.0) dg = 1.0;
        double zn = z - g / dg;
        if (!(lo < zn && zn < hi) && lo > -INFINITY && hi < INFINITY) zn = 0.5 * (lo + hi);
        if (fabs(zn - z) <= 1e-15 * (fabs(z) + fabs(a)) + 1e-300) return zn;
        z = zn;
    }
    return z;
}

static double df_bw_advance(double z, double dx, double A, double beta, double gamma,
                            double n) {
    if (dx == 0.0) return z;
    double s = dx > 0.0 ? 1.0 : -1.0, hx = dx / DF_BW_SUBSTEPS, g = 2.0 - sqrt(2.0);
    double w1 = 1.0 / (g * (2.0 - g)), w0 = (1.0 - g) * (1.0 - g) / (g * (2.0 - g));
    double wb = (1.0 - g) / (2.0 - g);
    for (int i = 0; i < DF_BW_SUBSTEPS; ++i) {
        double ph0, dph0;
        df_bw_phi(z, s, A, beta, gamma, n, &ph0, &dph0);
        double zg = df_bw_stage(z + 0.5 * g * hx * ph0, 0.5 * g * hx, s, A, beta, gamma, n,
                                z + g * hx * ph0);
        z = df_bw_stage(w1 * zg - w0 * z, wb * hx, s, A, beta, gamma, n, zg);
    }
    return z;
}

/* kernel.lg_level, lg_advance: LuGre friction through a free play, a closed-form map of the
 * rod's travel (the Stribeck level held at the interval's mean speed) */
static double df_lg_level(const double *p, double v, double dirn) {
    double r = v / p[P_LGVS];
    if (dirn < 0.0 && p[P_LGAS] > 0.0)
        return p[P_LGFCC] + (p[P_LGFSC] - p[P_LGFCC]) * exp(-r * r);
    return p[P_LGFC] + (p[P_LGFS] - p[P_LGFC]) * exp(-r * r);
}

static void df_lg_advance(const double *p, double *z, double *e, double *side, double dx,
                          double v) {
    if (dx == 0.0) return;
    double zgp = df_lg_level(p, v, 1.0) / p[P_LGS0], zgn = df_lg_level(p, v, -1.0) / p[P_LGS0];
    double hb = p[P_LGB], rest = dx;
    for (int i = 0; i < 4; ++i) {
        if (rest == 0.0) break;
        double sgn = rest > 0.0 ? 1.0 : -1.0;
        double zg = sgn > 0.0 ? zgp : zgn;
        if (*side == 0.0) {
            double room = sgn * hb - *e;
            if (fabs(rest) < fabs(room)) { *e += rest; rest = 0.0; }
            else { *e = sgn * hb; rest -= room; *side = sgn; }
        } else if (sgn == *side) {
            *z = sgn * zg + (*z - sgn * zg) * exp(-fabs(rest) / zg);
            rest = 0.0;
        } else {
            double dstar = zg * log1p(fabs(*z) / zg);
            if (fabs(rest) < dstar) {
                *z = sgn * zg + (*z - sgn * zg) * exp(-fabs(rest) / zg);
                rest = 0.0;
            } else { rest -= sgn * dstar; *z = 0.0; *side = 0.0; }
        }
    }
}

static double df_bw_force(const double *p, double x, double z) {
    return p[P_BWK] * (p[P_BWAL] * x + (1.0 - p[P_BWAL]) * z);
}

static void df_init_state(double *st, const double *p, const double *lp, double t0, double x0,
                          double tin0, int has_t, double u0) {
    double kt = p[P_KT], kc = p[P_KC], play = p[P_PLAY], kp = p[P_KPAR], fp = p[P_FPAR], xd;
    if (p[P_RIGID] > 0.0) xd = x0;
    else if (kp == 0.0) {
        if (fp > 0.0) xd = x0 - (play + fp / kt);
        else if (fp < 0.0) xd = x0 - (-play + fp / kc);
        else xd = x0;
    } else {
        double xd_t = (kt * (x0 - play) - fp) / (kt + kp);
        double xd_c = (kc * (x0 + play) - fp) / (kc + kp);
        double xd_0 = -fp / kp;
        if (x0 - xd_t > play) xd = xd_t;
        else if (x0 - xd_c < -play) xd = xd_c;
        else xd = xd_0;
    }
    double temp = has_t ? tin0 : (p[P_THM] > 0.0 ? p[P_TAMB] : p[P_TREF]);
    for (int i = 0; i < NS; ++i) st[i] = 0.0;
    st[S_T] = t0; st[S_X] = x0; st[S_TPREV] = t0; st[S_XPREV] = x0; st[S_XD] = xd;
    st[S_SP] = p[P_POS] > 0.0 ? df_pos_opening(xd, p[P_XH], p[P_XW]) : 0.0;
    st[S_TEMP] = temp; st[S_TIN] = has_t ? tin0 : 0.0;
    st[S_F] = p[P_RIGID] > 0.0 ? kp * x0 + fp : df_spring(x0 - xd, kt, kc, play);
    if (p[P_RIGID] > 0.0 && p[P_BW] > 0.0) st[S_F] += df_bw_force(p, x0, 0.0);
    st[S_CL] = df_secant(0.0, lp);
    st[S_U] = u0; st[S_UIN] = u0;
}

static double df_scale(const double *p, double temp, double sf, double sp) {
    double sc = 1.0;
    if (p[P_KAPPA] != 0.0) {
        sc = 1.0 - p[P_KAPPA] * (temp - p[P_TREF]);
        if (sc < 0.05) sc = 0.05;
    }
    if (p[P_FSD] > 0.0) sc *= 1.0 - sf * (1.0 - p[P_FSDR]);
    if (p[P_POS] > 0.0) sc *= 1.0 - sp * (1.0 - p[P_POSR]);
    return sc;
}

static double df_relax(double s, double target, double dt, double tau) {
    return target + (s - target) * exp(-dt / tau);
}

/* kernel._fsd_direction: the stroke's sign, 1 armed (its speed passed v_reverse), 0.5 not
   yet, 0 at rest; a reversal when an armed stroke's speed reaches zero, or an unarmed one's
   crosses it; returns whether the speed changed direction, and when (theta) */
static int df_fsd_direction(double d, double v0, double v, double vrev, double *nd,
                            double *theta) {
    *nd = d; *theta = 1.0;
    if (d == 0.0) {
        if (v > vrev || v < -vrev) {
            *nd = v > 0.0 ? 1.0 : -1.0;
            if (v != v0) *theta = fmin(fmax((*nd * vrev - v0) / (v - v0), 0.0), 1.0);
            return 1;
        }
        return 0;
    }
    double sg = d > 0.0 ? 1.0 : -1.0, vz = DF_FSD_ZERO * vrev;
    int armed = fabs(d) > 0.75;
    if ((armed && sg * v <= vz) || (!armed && sg * v < -vz)) {
        *nd = fabs(v) > vrev ? -sg : -0.5 * sg;
        *theta = sg * v0 > vz ? fmin(fmax((sg * v0 - vz) / (sg * v0 - sg * v), 0.0), 1.0)
                              : 0.0;
        return 1;
    }
    if (!armed && sg * v > vrev) *nd = sg;
    return 0;
}

static void df_fsd_update(const double *p, double h, double decay, double *q, double *sf,
                          double *d, double v0, double v) {
    double tau = p[P_TAUV], nd, theta, q0 = *q, s0 = *sf;
    int rev = df_fsd_direction(*d, v0, v, p[P_VREV], &nd, &theta);
    double tgt = q0 >= 1.0 ? 1.0 : 0.0;
    if (rev) {
        double s1 = df_relax(s0, tgt, theta * h, tau);
        *q = (1.0 - theta) * h / p[P_TOPEN];
        *sf = df_relax(s1, 0.0, (1.0 - theta) * h, tau);
        *d = nd;
        return;
    }
    if (nd != 0.0) {
        double q1 = q0 + h / p[P_TOPEN], s1;
        if (q0 < 1.0 && 1.0 <= q1) {
            double th = (1.0 - q0) / (q1 - q0);
            s1 = df_relax(s0, 0.0, th * h, tau);
            s1 = df_relax(s1, 1.0, (1.0 - th) * h, tau);
        } else s1 = tgt + (s0 - tgt) * decay;
        *q = q1 < 2.0 ? q1 : 2.0; *sf = s1; *d = nd;
        return;
    }
    *sf = tgt + (s0 - tgt) * decay;
}

static double df_thermal(const double *p, double h, double temp, double v, double fv) {
    return temp + h * (fv * v - p[P_GTH] * (temp - p[P_TAMB])) / p[P_CTH];
}

/* kernel._substeps, _valves_predicted, _valves_corrected */
static int df_substeps(double dt, double hinv, double dx, double dxinv, double *h) {
    int nsub = 1;
    double r = fmax(dt * hinv, fabs(dx) * dxinv);
    if (r > 1.0 + 1e-9) nsub = (int)ceil(r - 1e-9);
    *h = nsub == 1 ? dt : dt / nsub;
    return nsub;
}

/* kernel._pos_dxinv */
static double df_pos_dxinv(const double *p, double x0, double x1, double xd) {
    if (p[P_DXINV] == 0.0) return 0.0;
    double lo = fmin(fabs(x0), fabs(x1)), hi = fmax(fabs(x0), fabs(x1));
    if (x0 * x1 < 0.0) lo = 0.0;
    double reach = 2.0 * (fabs(x0 - xd) + fabs(x1 - x0)) + 0.5 * p[P_XW];
    if (hi + reach < p[P_XH] - 0.5 * p[P_XW] || lo - reach > p[P_XH] + 0.5 * p[P_XW])
        return 0.0;
    return p[P_DXINV];
}

static void df_valves_predicted(const double *p, int fsd, int pos, double q, double sf,
                                double decay, double xd_guess, double *sfp, double *spp) {
    *sfp = 0.0;
    *spp = 0.0;
    if (fsd) { double tgt = q >= 1.0 ? 1.0 : 0.0; *sfp = tgt + (sf - tgt) * decay; }
    if (pos) *spp = df_pos_opening(xd_guess, p[P_XH], p[P_XW]);
}

static int df_valves_corrected(const double *p, int fsd, int pos, double h, double decay,
                               double *q, double *sf, double *dr, double v0, double v,
                               double xd_end, double *sfp, double *spp) {
    int redo = 0;
    if (pos) {
        double sp2 = df_pos_opening(xd_end, p[P_XH], p[P_XW]);
        if (fabs(sp2 - *spp) > 1e-12) { *spp = sp2; redo = 1; }
    }
    if (fsd) {
        df_fsd_update(p, h, decay, q, sf, dr, v0, v);
        if (fabs(*sf - *sfp) > 1e-12) { *sfp = *sf; redo = 1; }
    }
    return redo;
}

/* kernel.sp_stage: one implicit stage of Spencer's model in w = x - y (safeguarded Newton
 * between the two lines that bound the residual) */
static void df_sp_stage(double aw, double az, double q, double c1xd, double al, double k0,
                        double dd, double A, double beta, double gamma, double n,
                        double *wout, double *zout) {
    double zy = A / (beta + gamma);
    zy = n == 1.0 ? zy : (n == 2.0 ? sqrt(zy) : pow(zy, 1.0 / n));
    double zb = fmax(fabs(az), zy);
    double slope = 1.0 / q + k0 / dd, base = aw / q + c1xd / dd;
    double lo = (base - al * zb / dd) / slope, hi = (base + al * zb / dd) / slope;
    double w = aw + q * (c1xd - al * az - k0 * aw) / dd / (1.0 + q * k0 / dd), z = az;
    if (!(lo <= w && w <= hi)) w = 0.5 * (lo + hi);
    int at_lo = 0, at_hi = 0;   /* a step beyond the bracket: to the bound it passed first */
    for (int it = 0; it < 100; ++it) {
        double b = w - aw, s = b >= 0.0 ? 1.0 : -1.0;
        z = df_bw_stage(az, b, s, A, beta, gamma, n, z);
        double r = b / q - (c1xd - al * z - k0 * w) / dd;
        if (r == 0.0) { *wout = w; *zout = z; return; }
        if (r > 0.0) hi = w; else lo = w;
        double ph, dph;
        df_bw_phi(z, s, A, beta, gamma, n, &ph, &dph);
        double den = 1.0 - b * dph;
        if (den < 1.0) den = 1.0;
        double dr = slope + al / dd * ph / den;
        double wn = dr > 0.0 ? w - r / dr : 0.5 * (lo + hi);
        double tol = 1e-14 * (fabs(w) + fabs(aw)) + 1e-300;
        if (fabs(wn - w) <= tol || hi - lo <= tol) {
            b = wn - aw;
            *zout = df_bw_stage(az, b, b >= 0.0 ? 1.0 : -1.0, A, beta, gamma, n, z);
            *wout = wn;
            return;
        }
        if (!(lo < wn && wn < hi)) {
            if (wn <= lo && !at_lo) { wn = lo; at_lo = 1; }
            else if (wn >= hi && !at_hi) { wn = hi; at_hi = 1; }
            else wn = 0.5 * (lo + hi);
        }
        w = wn;
    }
    *wout = w; *zout = z;
}

/* kernel.sp_input: the filtered control input at tau into an interval (exact) */
static double df_sp_input(const double *p, double u0, double v0, double sv, double tau) {
    double eta = p[P_SPETA];
    if (eta <= 0.0) return v0 + sv * tau;
    double e = exp(-eta * tau);
    return v0 + sv * tau + sv * expm1(-eta * tau) / eta + (u0 - v0) * e;
}

/* kernel.sp_coefficients: alpha, c0, c1 affine in the filtered input */
static void df_sp_coefficients(const double *p, double u, double *al, double *c0, double *c1) {
    *al = fmax(p[P_SPAL] + p[P_SPALB] * u, 0.0);
    *c0 = fmax(p[P_SPC0] + p[P_SPC0B] * u, 0.0);
    *c1 = fmax(p[P_SPC1] + p[P_SPC1B] * u, 1.0);
}

/* kernel.sp_advance: (w, z) over a sample interval with x'(tau) = U0 + U1 tau and the command
 * from v0 to v1, TR-BDF2 over ceil(dt hinv) sub-steps; returns w' at its end, the filtered
 * input *u and c1 there */
static double df_sp_advance(const double *p, double *w, double *z, double dt, double U0,
                            double U1, double hinv, double *u, double v0, double v1,
                            double *c1out) {
    double k0 = p[P_SPK0];
    double A = p[P_SPA], gam = p[P_SPG], bet = p[P_SPBR] * gam, n = p[P_SPN];
    double sv = (v1 - v0) / dt, u0 = *u;
    double h, g = 2.0 - sqrt(2.0);
    int nsub = df_substeps(dt, hinv, 0.0, 0.0, &h);
    double w1c = 1.0 / (g * (2.0 - g)), w0c = (1.0 - g) * (1.0 - g) / (g * (2.0 - g));
    double wb = (1.0 - g) / (2.0 - g), gd = 0.0;
    double al, c0, c1;
    df_sp_coefficients(p, u0, &al, &c0, &c1);
    for (int i = 0; i < nsub; ++i) {
        double ts = h * i, ph0, dph0, wg, zg;
        double dd = c0 + c1;
        double g0 = (c1 * (U0 + U1 * ts) - al * *z - k0 * *w) / dd;
        df_bw_phi(*z, g0 >= 0.0 ? 1.0 : -1.0, A, gam, bet, n, &ph0, &dph0);
        double q = 0.5 * g * h;
        df_sp_coefficients(p, df_sp_input(p, u0, v0, sv, ts + g * h), &al, &c0, &c1);
        df_sp_stage(*w + q * g0, *z + q * ph0 * g0, q, c1 * (U0 + U1 * (ts + g * h)), al, k0,
                    c0 + c1, A, gam, bet, n, &wg, &zg);
        double aw = w1c * wg - w0c * *w, az = w1c * zg - w0c * *z;
        q = wb * h;
        df_sp_coefficients(p, df_sp_input(p, u0, v0, sv, ts + h), &al, &c0, &c1);
        df_sp_stage(aw, az, q, c1 * (U0 + U1 * (ts + h)), al, k0, c0 + c1, A, gam, bet, n, w,
                    z);
        gd = (*w - aw) / q;
    }
    *u = df_sp_input(p, u0, v0, sv, dt);
    *c1out = c1;
    return gd;
}

/* Advance from the state's time to t1 with the input moving linearly to x1 (and the
 * temperature input to tin1); returns the force at t1 and updates st in place. */
static double df_advance(double *st, const double *p, const double *lp, double t1, double x1,
                         double tin1, int has_t, double u1) {
    double t0 = st[S_T], x0 = st[S_X], tprev = st[S_TPREV], xprev = st[S_XPREV];
    double xd = st[S_XD], vd = st[S_VD], g = st[S_G], q = st[S_Q], sf = st[S_SF];
    double dr = st[S_DIR], sp = st[S_SP], temp = st[S_TEMP], tin0 = st[S_TIN];
    double n = st[S_N], dv = st[S_DV], ee = st[S_EE], el = st[S_EL], cl = st[S_CL], force;
    double z = st[S_Z], uf = p[P_SP] > 0.0 ? st[S_U] : u1;
    double lge = st[S_LGE], lgc = st[S_LGC];
    double dt = t1 - t0, m = p[P_MASS];
    int lag = p[P_TAUL] > 0.0;
    double tau_l = p[P_TAUL];
    const double *lpk = lag ? DF_LPU : lp;
    int fsd = p[P_FSD] > 0.0, pos = p[P_POS] > 0.0, thm = p[P_THM] > 0.0;
    if (p[P_RIGID] > 0.0) {
        double h = dt, v;
        if (n >= 1.0) {
            double h1 = t0 - tprev;
            double a = (2.0 * h + h1) / (h * (h + h1));
            double b = -(h + h1) / (h * h1);
            double c = h / (h1 * (h + h1));
            v = a * x1 + b * x0 + c * xprev;
        } else v = (x1 - x0) / h;
        if (has_t) temp = tin1;
        if (pos) sp = df_pos_opening(x1, p[P_XH], p[P_XW]);
        if (fsd) df_fsd_update(p, h, exp(-h / p[P_TAUV]), &q, &sf, &dr, vd, v);
        double sc = df_scale(p, temp, sf, sp);
        double fv = sc * df_law_pwl(v, lp).f;
        if (p[P_FC] != 0.0 || p[P_FCC] != 0.0) { double ff, dff; df_friction(v, p[P_FC], p[P_FCC], p[P_VEPS], p[P_FRAMP], &ff, &dff); fv += ff; }
        if (thm) temp = df_thermal(p, h, temp, v, fv);
        dv = v - vd; xd = x1; vd = v;
        force = fv + p[P_KPAR] * x1 + p[P_FPAR];
        if (p[P_BW] > 0.0) {
            z = df_bw_advance(z, x1 - x0, p[P_BWA], p[P_BWB], p[P_BWG] * p[P_BWB], p[P_BWN]);
            force += df_bw_force(p, x1, z);
        }
        if (p[P_LG] > 0.0) {
            df_lg_advance(p, &z, &lge, &lgc, x1 - x0, (x1 - x0) / h);
            force += p[P_LGS0] * z;
        }
        if (p[P_SP] > 0.0) {  /* Spencer: y kept in S_XD, z in S_Z */
            double s2 = (x1 - x0) / h;
            double U1 = n >= 1.0 ? 2.0 * (s2 - (x0 - xprev) / (t0 - tprev)) / (h + t0 - tprev)
                                 : 0.0;
            double U0 = s2 - 0.5 * U1 * h, w = x0 - st[S_XD];
            double c1;
            double gw = df_sp_advance(p, &w, &z, h, U0, U1, p[P_HINV], &uf, st[S_UIN], u1, &c1);
            xd = x1 - w;
            vd = (U0 + U1 * h) - gw;
            force += c1 * vd;
        }
    } else if (m == 0.0) {
        double s2 = (x1 - x0) / dt, U1 = 0.0;
        if (n >= 1.0) {
            double h1 = t0 - tprev;
            U1 = 2.0 * (s2 - (x0 - xprev) / h1) / (dt + h1);
        }
        double U0 = s2 - 0.5 * U1 * dt;
        int scaled = fsd || pos || p[P_KAPPA] != 0.0 || lag;
        /* kernel.advance: no valve sub-steps while the FSD valve is settled (P_HSET); an
           interval holding a reversal solved again from its start at P_HINV */
        double hinv = p[P_HINV];
        int settled = 0;
        if (fsd && !lag) {
            double tgt = q >= 1.0 ? 1.0 : 0.0;
            if (fabs(sf - tgt) <= DF_FSD_SETTLED && (q >= 1.0 || q + dt / p[P_TOPEN] < 1.0)) {
                settled = 1;
                hinv = p[P_HSET];
            }
        }
        double dr_in = dr;
        for (int attempt = 0; attempt < 2; ++attempt) {
            if (attempt == 1) {
                xd = st[S_XD]; vd = st[S_VD]; g = st[S_G]; q = st[S_Q]; sf = st[S_SF];
                dr = st[S_DIR]; sp = st[S_SP]; temp = st[S_TEMP]; dv = st[S_DV]; ee = st[S_EE];
                el = st[S_EL]; cl = st[S_CL];
            }
            double h;
            int nsub = df_substeps(dt, hinv, x1 - x0, df_pos_dxinv(p, x0, x1, xd), &h);
            double decay = fsd ? exp(-h / p[P_TAUV]) : 0.0;
            double ih = 1.0 / h;
            for (int i = 0; i < nsub; ++i) {
                double ts = h * i;
                double xs = x0 + (U0 + 0.5 * U1 * ts) * ts;
                double u0 = U0 + U1 * ts;
                double xa = (i == nsub - 1) ? x1 : x0 + (U0 + 0.5 * U1 * (ts + h)) * (ts + h);
                if (has_t) temp = tin0 + (tin1 - tin0) * ((i + 1.0) / nsub);
                double d0 = xs - xd, v0 = vd, sfp, spp, d1, v, fv;
                df_valves_predicted(p, fsd, pos, q, sf, decay, xd + 0.5 * h * v0, &sfp, &spp);
                double sc = scaled ? df_scale(p, temp, sfp, spp) : 1.0;
                double cm = 1.0, tl0 = 0.0, cl1 = 0.0, cm1 = 0.0, cx;
                if (lag) {
                    double ff0, dff0;
                    df_friction(v0, p[P_FC], p[P_FCC], p[P_VEPS], p[P_FRAMP], &ff0, &dff0);
                    double fd0 = (df_spring(d0, p[P_KT], p[P_KC], p[P_PLAY]) - p[P_KPAR] * xd
                                  - p[P_FPAR] - ff0) / sc;
                    tl0 = df_lag_target(fd0, v0, lp);
                    df_lag(cl, tl0, tl0, h, tau_l, &cx, &cm);
                }
                df_exact_substep(h, xs, u0, U1, d0, v0, sc * cm, p, lpk, scaled, ih, &g, &ee, &el,
                                 &d1, &v, &fv);
                int redo = df_valves_corrected(p, fsd, pos, h, decay, &q, &sf, &dr, v0, v,
                                               0.5 * (xd + xa - d1), &sfp, &spp);
                if (lag) {
                    double ff1, dff1;
                    df_friction(v, p[P_FC], p[P_FCC], p[P_VEPS], p[P_FRAMP], &ff1, &dff1);
                    double fd1 = (fv - ff1) / sc;
                    df_lag(cl, tl0, df_lag_target(fd1, v, lp), h, tau_l, &cl1, &cm1);
                    if (fabs(cm1 - cm) > 1e-12 * fabs(cm)) redo = 1;
                    cm = cm1;
                }
                if (redo) {
                    sc = df_scale(p, temp, sfp, spp);
                    df_exact_substep(h, xs, u0, U1, d0, v0, sc * cm, p, lpk, 1, ih, &g, &ee, &el,
                                     &d1, &v, &fv);
                }
                if (lag) cl = cl1;
                xd = xa - d1;
                sp = pos ? df_pos_opening(xd, p[P_XH], p[P_XW]) : spp;
                dv = v - v0;
                vd = v;
                if (thm) temp = df_thermal(p, h, temp, v, fv);
            }
            if (!(settled && (dr > 0.0) != (dr_in > 0.0))) break;
            hinv = p[P_HINV];
        }
        force = df_spring(x1 - xd, p[P_KT], p[P_KC], p[P_PLAY]);
    } else {
        double h;
        int nsub = df_substeps(dt, p[P_HINV], x1 - x0, df_pos_dxinv(p, x0, x1, xd), &h);
        double decay = fsd ? exp(-h / p[P_TAUV]) : 0.0;
        double dx = nsub > 1 ? (x1 - x0) / nsub : x1 - x0;
        for (int i = 0; i < nsub; ++i) {
            double xa = (i == nsub - 1) ? x1 : x0 + dx * (i + 1.0);
            if (has_t) temp = tin0 + (tin1 - tin0) * ((i + 1.0) / nsub);
            double xd0 = xd, v0 = vd, g0 = g, sfp, spp, v, fv;
            df_valves_predicted(p, fsd, pos, q, sf, decay, xd0 + 0.5 * h * v0, &sfp, &spp);
            double sc = df_scale(p, temp, sfp, spp);
            double cm = 1.0, tl0 = 0.0, cl1 = 0.0, cm1 = 0.0, cx;
            if (lag) {
                tl0 = df_lag_target(cl * v0, v0, lp);
                df_lag(cl, tl0, tl0, h, tau_l, &cx, &cm);
            }
            df_solve(v0 + dv, m, h, v0, g0, xd0, xa, p, lpk, sc * cm, &v, &g, &fv);
            int redo = df_valves_corrected(p, fsd, pos, h, decay, &q, &sf, &dr, v0, v,
                                           xd0 + 0.25 * h * (v0 + v), &sfp, &spp);
            if (lag) {
                double cp;
                df_lag(cl, tl0, tl0, h, tau_l, &cp, &cx);
                df_lag(cl, tl0, df_lag_target(cp * v, v, lp), h, tau_l, &cl1, &cm1);
                if (fabs(cm1 - cm) > 1e-12 * fabs(cm)) redo = 1;
                cm = cm1;
            }
            if (redo) {
                sc = df_scale(p, temp, sfp, spp);
                df_solve(v, m, h, v0, g0, xd0, xa, p, lpk, sc * cm, &v, &g, &fv);
            }
            if (lag) cl = cl1;
            xd = xd0 + 0.5 * h * (v0 + v);
            sp = pos ? df_pos_opening(xd, p[P_XH], p[P_XW]) : spp;
            dv = v - v0;
            vd = v;
            if (thm) temp = df_thermal(p, h, temp, v, fv);
        }
        force = df_spring(x1 - xd, p[P_KT], p[P_KC], p[P_PLAY]);
    }
    st[S_T] = t1; st[S_X] = x1; st[S_TPREV] = t0; st[S_XPREV] = x0; st[S_XD] = xd;
    st[S_VD] = vd; st[S_G] = g; st[S_Q] = q; st[S_SF] = sf; st[S_DIR] = dr; st[S_SP] = sp;
    st[S_TEMP] = temp; st[S_TIN] = tin1; st[S_F] = force; st[S_N] = n + 1.0; st[S_DV] = dv;
    st[S_EE] = ee; st[S_EL] = el; st[S_CL] = cl; st[S_Z] = z; st[S_U] = uf; st[S_UIN] = u1;
    st[S_LGE] = lge; st[S_LGC] = lgc;
    return force;
}

/* ---- the actuator of an active yaw damper (models/actuator.py, line by line) ------------ */
/* tau f' = u - f over h for a target moving linearly from u0 to u1 (exact) */
static double df_act_lag(double f0, double u0, double u1, double h, double tau) {
    if (h <= 0.0) return f0;
    double r = h / tau;
    double em = -expm1(-r);
    double w = r > 1e-6 ? em / r : 1.0 - 0.5 * r;
    return u1 + (f0 - u0) * (1.0 - em) - (u1 - u0) * w;
}

/* the actuator force after a step h: command c0 -> c1 [N] and stroke x0 -> x1 [m] linear,
 * cut where the stroke crosses +-stroke_limit and the command +-f_max; each piece exact */
static double df_actuator_step(double fa, double h, double c0, double c1, double x0, double x1,
                               double f_max, double tau, double stroke_limit) {
    double cuts[6];
    int n = 0;
    cuts[n++] = 0.0;
    const double lvl[4] = {stroke_limit, -stroke_limit, f_max, -f_max};
    for (int k = 0; k < 4; ++k) {
        double a = k < 2 ? x0 : c0, b = k < 2 ? x1 : c1;
        if ((a - lvl[k]) * (b - lvl[k]) < 0.0) cuts[n++] = (lvl[k] - a) / (b - a);
    }
    cuts[n++] = 1.0;
    for (int i = 1; i < n; ++i) {  /* insertion sort */
        double v = cuts[i];
        int j = i - 1;
        while (j >= 0 && cuts[j] > v) { cuts[j + 1] = cuts[j]; --j; }
        cuts[j + 1] = v;
    }
    for (int i = 0; i < n - 1; ++i) {
        double ta = cuts[i], tb = cuts[i + 1];
        if (tb <= ta) continue;
        double tm = 0.5 * (ta + tb), ua = 0.0, ub = 0.0;
        if (fabs(x0 + tm * (x1 - x0)) <= stroke_limit) {
            ua = fmin(fmax(c0 + ta * (c1 - c0), -f_max), f_max);
            ub = fmin(fmax(c0 + tb * (c1 - c0), -f_max), f_max);
        }
        fa = df_act_lag(fa, ua, ub, (tb - ta) * h, tau);
    }
    return fa;
}
#endif
