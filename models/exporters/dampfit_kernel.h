/* dampfit damper kernel in C: a line-by-line port of models/kernel.py (the numba kernel).
 * Same parameter vector p[NP] and law table lp[], same state vector, same arithmetic, so that
 * an FMU built on it reproduces `dampfit simulate` sample for sample.  See models/kernel.py for
 * the equations (series spring, piston node with optional mass, dashpot law scaled by the
 * valve and thermal states, implicit trapezoidal sub-steps solved by safeguarded Newton). */
#ifndef DAMPFIT_KERNEL_H
#define DAMPFIT_KERNEL_H
#include <math.h>

enum { P_KT, P_KC, P_PLAY, P_MASS, P_KPAR, P_FPAR, P_LAW, P_FC, P_VEPS,
       P_FSD, P_TOPEN, P_FSDR, P_TAUV, P_VREV,
       P_POS, P_XH, P_POSR, P_XW,
       P_KAPPA, P_TREF, P_THM, P_CTH, P_GTH, P_TAMB,
       P_HINV, P_RIGID, NP };

enum { S_T, S_X, S_TPREV, S_XPREV, S_XD, S_VD, S_G, S_Q, S_SF, S_DIR, S_SP, S_TEMP, S_TIN,
       S_F, S_N, S_DV, NS };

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

static void df_friction(double v, double fc, double veps, double *f, double *df) {
    double q = 1.0 / sqrt(v * v + veps * veps);
    *f = fc * v * q;
    *df = fc * veps * veps * q * q * q;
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
    double llo = L.lo, lhi = L.hi, ff = 0.0, dff = 0.0;
    if (p[P_FC] != 0.0) {
        df_friction(v, p[P_FC], p[P_VEPS], &ff, &dff);
        llo = v; lhi = v;
    }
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

static void df_init_state(double *st, const double *p, double t0, double x0, double tin0,
                          int has_t) {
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

static void df_fsd_update(const double *p, double h, double decay, double *q, double *sf,
                          double *d, double v0, double v) {
    double tau = p[P_TAUV], vrev = p[P_VREV], nd, q0 = *q, s0 = *sf;
    if (v > vrev) nd = 1.0; else if (v < -vrev) nd = -1.0; else nd = *d;
    double tgt = q0 >= 1.0 ? 1.0 : 0.0;
    if (nd != *d) {
        double theta = 1.0;
        if (v != v0) {
            theta = (nd * vrev - v0) / (v - v0);
            theta = fmin(fmax(theta, 0.0), 1.0);
        }
        double s1 = df_relax(s0, tgt, theta * h, tau);
        *q = (1.0 - theta) * h / p[P_TOPEN];
        *sf = df_relax(s1, 0.0, (1.0 - theta) * h, tau);
        *d = nd;
        return;
    }
    if (nd != 0.0) {
        double q1 = q0 + h / p[P_TOPEN], s1;
        if (q0 < 1.0 && 1.0 <= q1) {
            double theta = (1.0 - q0) / (q1 - q0);
            s1 = df_relax(s0, 0.0, theta * h, tau);
            s1 = df_relax(s1, 1.0, (1.0 - theta) * h, tau);
        } else s1 = tgt + (s0 - tgt) * decay;
        *q = q1 < 2.0 ? q1 : 2.0; *sf = s1; *d = nd;
        return;
    }
    *sf = tgt + (s0 - tgt) * decay;
}

static double df_thermal(const double *p, double h, double temp, double v, double fv) {
    return temp + h * (fv * v - p[P_GTH] * (temp - p[P_TAMB])) / p[P_CTH];
}

/* Advance from the state's time to t1 with the input moving linearly to x1 (and the
 * temperature input to tin1); returns the force at t1 and updates st in place. */
static double df_advance(double *st, const double *p, const double *lp, double t1, double x1,
                         double tin1, int has_t) {
    double t0 = st[S_T], x0 = st[S_X], tprev = st[S_TPREV], xprev = st[S_XPREV];
    double xd = st[S_XD], vd = st[S_VD], g = st[S_G], q = st[S_Q], sf = st[S_SF];
    double dr = st[S_DIR], sp = st[S_SP], temp = st[S_TEMP], tin0 = st[S_TIN];
    double n = st[S_N], dv = st[S_DV], force;
    double dt = t1 - t0, m = p[P_MASS];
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
        if (p[P_FC] != 0.0) { double ff, dff; df_friction(v, p[P_FC], p[P_VEPS], &ff, &dff); fv += ff; }
        if (thm) temp = df_thermal(p, h, temp, v, fv);
        dv = v - vd; xd = x1; vd = v;
        force = fv + p[P_KPAR] * x1 + p[P_FPAR];
    } else {
        int nsub = 1;
        double r = dt * p[P_HINV];
        if (r > 1.0 + 1e-9) nsub = (int)ceil(r - 1e-9);
        double h = nsub == 1 ? dt : dt / nsub;
        double decay = fsd ? exp(-h / p[P_TAUV]) : 0.0;
        double dx = nsub > 1 ? (x1 - x0) / nsub : x1 - x0;
        for (int i = 0; i < nsub; ++i) {
            double xa = (i == nsub - 1) ? x1 : x0 + dx * (i + 1.0);
            if (has_t) temp = tin0 + (tin1 - tin0) * ((i + 1.0) / nsub);
            double xd0 = xd, v0 = vd, g0 = g, sfp = 0.0, spp = 0.0, v, fv;
            if (fsd) { double tgt = q >= 1.0 ? 1.0 : 0.0; sfp = tgt + (sf - tgt) * decay; }
            if (pos) spp = df_pos_opening(xd0 + h * v0, p[P_XH], p[P_XW]);
            double sc = df_scale(p, temp, sfp, spp);
            df_solve(v0 + dv, m, h, v0, g0, xd0, xa, p, lp, sc, &v, &g, &fv);
            int redo = 0;
            if (pos) {
                double sp2 = df_pos_opening(xd0 + 0.5 * h * (v0 + v), p[P_XH], p[P_XW]);
                if (fabs(sp2 - spp) > 1e-12) { spp = sp2; redo = 1; }
            }
            if (fsd) {
                df_fsd_update(p, h, decay, &q, &sf, &dr, v0, v);
                if (fabs(sf - sfp) > 1e-12) { sfp = sf; redo = 1; }
            }
            if (redo) {
                sc = df_scale(p, temp, sfp, spp);
                df_solve(v, m, h, v0, g0, xd0, xa, p, lp, sc, &v, &g, &fv);
            }
            sp = spp;
            xd = xd0 + 0.5 * h * (v0 + v);
            dv = v - v0;
            vd = v;
            if (thm) temp = df_thermal(p, h, temp, v, fv);
        }
        force = df_spring(x1 - xd, p[P_KT], p[P_KC], p[P_PLAY]);
    }
    st[S_T] = t1; st[S_X] = x1; st[S_TPREV] = t0; st[S_XPREV] = x0; st[S_XD] = xd;
    st[S_VD] = vd; st[S_G] = g; st[S_Q] = q; st[S_SF] = sf; st[S_DIR] = dr; st[S_SP] = sp;
    st[S_TEMP] = temp; st[S_TIN] = tin1; st[S_F] = force; st[S_N] = n + 1.0; st[S_DV] = dv;
    return force;
}
#endif
