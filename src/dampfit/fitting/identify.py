r"""Joint identification of a damper model over a whole campaign, with lmfit.

Objective.  For every test i, the model is simulated over the whole conditioned test (ramps
included, so the state is right when the evaluated cycles start) on its decimated time base;
the residual :math:`r_i = F_{sim} - F_{meas}` is taken on the evaluated (steady) cycles only,
minus the test's own load-cell offset, and scaled by
:math:`1 / (\mathrm{RMS}_i \sqrt{n_i})` with :math:`\mathrm{RMS}_i` the RMS of the test's
measured force and :math:`n_i` its number of evaluated samples.  Every test therefore weighs the same,
and the small fast tests that carry the series-stiffness information are not drowned by the
large strokes.  The per-test offsets enter linearly, so they are profiled out exactly (variable
projection: the residual is centred per test) and reported afterwards; the damper parameters
are fitted by lmfit's ``least_squares`` (trust-region reflective with bounds).

Internal step.  The simulation sub-step is fixed for a whole fit (from the starting values),
so that the residual is a smooth function of the parameters; after the fit it is
checked against the step the final parameters ask for, and the fit is polished once more if
it was too coarse.

Uncertainty.  Standard errors come from the Jacobian at the optimum, scaled by the residual
variance and inflated by :math:`\sqrt{n / n_{eff}}`, with :math:`n_{eff} = n (1 - \rho)/(1 + \rho)`
from the lag-1 autocorrelation :math:`\rho` of the residual: force samples are strongly
autocorrelated when the model misses something, and a white-noise formula would then claim far
too much certainty.
"""
from __future__ import annotations

import math
import os
import time
from concurrent.futures import ThreadPoolExecutor

import lmfit
import numpy as np

from dampfit import models
from dampfit.bench.campaign import Campaign
from dampfit.common.notes import Note
from dampfit.common.progress import Progress
from dampfit.fitting.fitoptions import FTOL, SEARCH_FTOL, FitOptions
from dampfit.fitting.blas import on_one_blas_thread
from dampfit.fitting.fiterrors import FitError
from dampfit.fitting.prepare import FitTest, Prepared, as_prepared, prepare
from dampfit.fitting.result import FitResult, _prob
from dampfit.fitting.starts import (bilinear_start, fv_samples, model_ratio_name, peak_force_points,
                                    peak_points, starting_values, stiffness_start, valve_names,
                                    valve_starts, whole_cycles)
from dampfit.models.kernel import P_MASS as K_MASS
from dampfit.models.signals import loop_work
from dampfit.models.simulation import (Series, compiled, internal_step, internal_stroke,
                                       simulate_compiled)

# re-exported: the fit's data preparation, result and starting values live in their own modules
__all__ = [
    "FTOL",
    "SEARCH_FTOL",
    "FitError",
    "FitOptions",
    "FitResult",
    "FitTest",
    "Fitter",
    "Prepared",
    "_prob",
    "as_prepared",
    "bilinear_start",
    "fv_samples",
    "identifiability_warnings",
    "identify",
    "model_ratio_name",
    "peak_force_points",
    "peak_points",
    "prepare",
    "starting_values",
    "stiffness_start",
    "unidentified",
    "valve_names",
    "valve_starts",
    "whole_cycles",
]


# smallest internal sub-step a fit uses: a parameter set on its way through a region of tiny
# damping slopes (c/k of microseconds) must not make one evaluation take minutes
H_FLOOR = 5e-6

# the end of a local fit: an iteration that lowers the cost by less than FTOL of it (scipy's
# least_squares ftol; its default, a fit to the last digits of the cost).  The diagnosis's
# search fits stop at SEARCH_FTOL (1e-6 of the cost is 5e-7 of the NRMSE, three decades below
# the gains it decides by): on the FSAE heat-gun records half the evaluations went to fits
# creeping along flat valleys by 1e-5 of the cost per iteration, the findings the same to five
# digits without them
# (FTOL and SEARCH_FTOL live in dampfit.fitting.fitoptions, with the options they default)
# a second start's fit replaces the first when its cost is lower by this share (0.5 % of the
# NRMSE): a valley clearly better, not one of the noise
KNEE_RESTART_GAIN = 0.01


def default_threads() -> int:
    """The threads a fit simulates its tests on when none is asked: ``DAMPFIT_THREADS`` from
    the environment (a positive integer), else two, or one on a single-core machine.  A
    process that runs several fits side by side (a Dask worker, a parallel test run) sets
    ``DAMPFIT_THREADS=1``.

    Raises
    ------
    FitError
        When ``DAMPFIT_THREADS`` is not a positive integer.
    """
    env = os.environ.get("DAMPFIT_THREADS", "").strip()
    if env:
        try:
            n = int(env)
        except ValueError:
            n = 0
        if n < 1:
            raise FitError(f"DAMPFIT_THREADS={env!r}: expected a positive whole number of threads")
        return n
    return max(1, min(2, os.cpu_count() or 1))


def control_input(ft) -> float | None:
    """A prepared test's control input (A or V) as its operating point states it, or None.

    Parameters
    ----------
    ft : FitTest
        The prepared test.
    """
    op = getattr(ft.test, "control", None)
    return None if op is None else float(op.value)


class Fitter:
    """Fits ``model`` to prepared tests.  ``offsets``: "per_test" (profiled, default),
    "shared" (one profiled offset), or "none"."""

    def __init__(self, model, tests: list[FitTest], offsets: str = "per_test",
                 fixed: dict[str, float] | None = None, threads: int | None = None,
                 h_max: float | None = None, progress=None, ftol: float = FTOL):
        """``h_max``: a fixed internal step [s] for every simulation (None: :meth:`fit`
        chooses it from its starts); ``progress``: a :class:`Progress` the residual reports
        to outside :meth:`fit` (which makes its own when asked); ``ftol``: a local fit ends
        when an iteration lowers the cost by less than this share of it.  A context manager: leaving
        it releases the worker threads; ``threads`` None: :func:`default_threads`."""
        self.model = models.get_model(model)
        if self.model.has("offset"):
            raise FitError("do not add 'offset' to the fitted model: load-cell offsets are "
                           "fitted per test (or shared with offsets='shared')")
        self.tests = tests
        self.offsets = offsets
        self.fixed = dict(fixed or {})
        self.threads = max(1, default_threads() if threads is None else threads)
        self._pool = ThreadPoolExecutor(self.threads) if self.threads > 1 else None
        self.has_temperature = all(t.temperature is not None for t in tests)
        self.h_max = h_max
        self._given_h = h_max is not None
        # the position by-pass's sub-step in stroke, fixed like h_max (None: the model's)
        self.dx_max = None
        self._series = self._acc = self._split = None
        self._progress = progress
        self.nfev = 0
        self.ftol = ftol
        self._last = None               # (values, residual) of the last evaluation
        self._minimizer_running = None  # the lmfit Minimizer of the run under way

    def __enter__(self) -> Fitter:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # -- simulation --------------------------------------------------------------------------
    def _inputs(self):
        """Each test's checked input series and its acceleration channel, made once: an
        evaluation compiles the model once and only runs the kernel per test."""
        if self._series is None:
            use_t = (self.has_temperature and self.model.has("thermal_fade")
                     and not self.model.has("thermal_mass"))
            # Spencer's model follows each test's control input (its operating point; the
            # input laws' slopes multiply it): a test without one is at 0
            use_u = self.model.has("spencer")
            self._series = [Series(ft.t, ft.x, ft.temperature if use_t else None,
                                   control_input(ft) if use_u else None)
                            for ft in self.tests]
            # the moving mass of the bench multiplies the conditioned (low-passed) acceleration
            self._acc = [ft.test.channels.get("acceleration") for ft in self.tests]
        return self._series, self._acc

    def simulate_all(self, values: dict[str, float], serial: bool = False) -> list[np.ndarray]:
        """The simulated force [N] of every test (in the order of ``self.tests``) at
        ``values``: the model compiled once, the tests on the thread pool when there is one
        (longest tests first); a test whose file the lab filtered before export through the
        same filter (:attr:`FitTest.lab_filter`).

        Parameters
        ----------
        values : dict
            Every model parameter's value (SI).
        serial : bool
            Run the tests one after the other on this thread (a Jacobian column, itself
            on the pool).
        """
        series, acc = self._inputs()
        spec = compiled(self.model, values, h_max=self.h_max, dx_max=self.dx_max)
        out: list = [None] * len(series)

        def run(idx):
            for i in idx:
                out[i] = simulate_compiled(spec, series[i], acc[i])
                w = self.tests[i].lab_filter
                if w is not None:   # as the lab filtered the measured force
                    out[i] = w @ out[i]

        if self._pool is None or serial:
            run(range(len(series)))
            return out
        # one share of the tests per thread, this one included (a future per test costs more
        # than a short kernel run): shares of equal sample counts, longest tests first
        shares = self._shares()
        futs = [self._pool.submit(run, sh) for sh in shares[1:]]
        run(shares[0])
        for f in futs:
            f.result()
        return out

    def _shares(self) -> list[list[int]]:
        """The tests split into ``threads`` shares of about equal sample counts (greedy,
        longest first)."""
        if self._split is None:
            dur = [len(ft.t) for ft in self.tests]
            shares = [[] for _ in range(self.threads)]
            load = [0.0] * self.threads
            for i in sorted(range(len(dur)), key=lambda i: -dur[i]):
                j = load.index(min(load))
                shares[j].append(i)
                load[j] += dur[i]
            self._split = [sh for sh in shares if sh] or [[]]
        return self._split

    @on_one_blas_thread
    def residual_parts(self, values, serial: bool = False
                       ) -> tuple[list[np.ndarray], list[np.ndarray], dict[str, float]]:
        """Simulated forces, residuals and load-cell offsets at ``values``.

        The residual of a test is simulated minus measured force [N] on its fitted samples
        (its mask), the offset removed as ``self.offsets`` says: "per_test" subtracts each
        test's mean, "shared" one mean over all tests weighted by ``weight^2``, "none"
        nothing.  The offsets returned [N] are what the simulation needs added to match the
        measurement.

        Parameters
        ----------
        values : dict
            Every model parameter's value (SI).
        serial : bool
            See :meth:`simulate_all`.
        """
        sims = self.simulate_all(values, serial)
        raw = [(s - ft.force)[ft.mask] for s, ft in zip(sims, self.tests)]
        offs = {}
        if self.offsets == "per_test":
            for ft, r in zip(self.tests, raw):
                offs[ft.name] = -float(r.mean())
            parts = [r - r.mean() for r in raw]
        elif self.offsets == "shared":
            w2 = np.array([ft.weight ** 2 for ft in self.tests])
            num = sum(w * r.sum() for w, r in zip(w2, raw))
            den = sum(w * len(r) for w, r in zip(w2, raw))
            o = num / den
            offs = {ft.name: -float(o) for ft in self.tests}
            parts = [r - o for r in raw]
        else:
            parts = raw
        return sims, parts, offs

    def residual(self, params: lmfit.Parameters) -> np.ndarray:
        """lmfit's objective: the concatenated residuals (offsets removed), each scaled by
        its test's weight 1 / (force RMS sqrt(n)), so dimensionless; a flat 1e3 where the
        model refuses the values or the result is not finite.  Counts evaluations and reports
        progress.

        Parameters
        ----------
        params : lmfit.Parameters
            The varied parameters; the fixed ones are added from ``self.fixed``.
        """
        values = {**self.fixed, **{k: p.value for k, p in params.items()}}
        self.nfev += 1
        out = self._objective(values)
        # kept for the Jacobian at this point (least_squares asks for it right after)
        self._last = (tuple(values.items()), out)
        if self._progress is not None:
            self._progress.update(self.nfev, float(out @ out))
        return out

    def _objective(self, values: dict[str, float], serial: bool = False) -> np.ndarray:
        """The scaled residual vector of :meth:`residual` at ``values`` (SI, every
        parameter), touching no shared state but the kernels' (safe on the pool's threads)."""
        try:
            _, parts, _ = self.residual_parts(values, serial)
        except models.ModelError:
            return np.full(sum(ft.n for ft in self.tests), 1e3)
        out = np.concatenate([p * ft.weight for p, ft in zip(parts, self.tests)])
        if not np.all(np.isfinite(out)):
            return np.full(len(out), 1e3)
        return out

    def jacobian(self, params: lmfit.Parameters) -> np.ndarray:
        """The Jacobian of :meth:`residual` by forward differences, its columns (one
        simulation of the whole campaign each) on the thread pool.

        The steps are scipy's own for ``least_squares(jac="2-point")``
        (``scipy.optimize._numdiff.approx_derivative``: h = sqrt(eps) max(1, |x|), reversed
        where a bound is nearer), so the fit follows the same path as with scipy's Jacobian;
        only where the columns run differs.  The columns, not the tests, are dealt to the
        threads when they share the work out better (a single long record is one share of
        tests: one busy thread).  The evaluations are added to
        the minimizer's count, which ends a fit at its ``max_nfev`` as before.

        Parameters
        ----------
        params : lmfit.Parameters
            The point (lmfit has set the varied values).
        """
        from scipy.optimize._numdiff import approx_derivative

        base = {**self.fixed, **{k: p.value for k, p in params.items()}}
        names = [k for k, p in params.items() if p.vary]
        x0 = np.array([base[k] for k in names], dtype=float)
        lb = np.array([params[k].min for k in names], dtype=float)
        ub = np.array([params[k].max for k in names], dtype=float)
        key = tuple(base.items())
        if self._last is not None and self._last[0] == key:
            f0 = self._last[1]
        else:
            f0 = self._objective(base)
            self.nfev += 1

        mini = self._minimizer_running
        if mini is not None and mini.result.nfev + len(names) > mini.max_nfev:
            # lmfit's own end of a fit out of evaluations (its residual raises the same),
            # at the point reached rather than at a column's step from it
            mini.result.nfev = mini.max_nfev + 1
            mini.result.last_internal_values = x0
            mini.result.aborted, mini.result.success = True, False
            mini.result.message = f"Fit aborted: number of function evaluations > {mini.max_nfev}"
            raise lmfit.minimizer.AbortFitException(
                f"fit aborted: too many function evaluations {mini.max_nfev}")
        by_columns = self._pool is not None and self._column_share(len(names)) > self._test_share()

        def column(x):   # on a pool thread its tests run one after the other
            return self._objective({**base, **dict(zip(names, x))}, serial=by_columns)

        J = approx_derivative(column, x0, method="2-point", f0=f0, bounds=(lb, ub),
                              workers=self._pool.map if by_columns else None)
        self.nfev += len(names)
        if mini is not None:
            mini.result.nfev += len(names)
        return J

    def _test_share(self) -> float:
        """How well the tests' shares keep the threads busy: total samples over threads
        times the largest share (1: evenly)."""
        n = [len(ft.t) for ft in self.tests]
        loads = [sum(n[i] for i in sh) for sh in self._shares()]
        return sum(n) / (self.threads * max(max(loads), 1))

    def _column_share(self, columns: int) -> float:
        """How well ``columns`` Jacobian columns dealt to the threads keep them busy."""
        return columns / (self.threads * math.ceil(max(columns, 1) / self.threads))

    @on_one_blas_thread
    def _minimize(self, params: lmfit.Parameters, max_nfev: int):
        """One lmfit ``least_squares`` run from ``params`` with :meth:`jacobian`; returns
        (result, minimizer)."""
        mini = lmfit.Minimizer(self.residual, params)
        self._minimizer_running = mini
        try:
            res = mini.minimize(method="least_squares", max_nfev=max_nfev, x_scale="jac",
                                jac=self.jacobian, ftol=self.ftol)
        finally:
            self._minimizer_running = None
        return res, mini

    # -- fitting -----------------------------------------------------------------------------
    def make_params(self, start: dict[str, float]) -> lmfit.Parameters:
        """lmfit Parameters for every model parameter not held fixed: its value from
        ``start`` (else the model default) clipped to its bounds, with the model's bounds and
        vary flag.

        Parameters
        ----------
        start : dict
            Starting values (SI) by parameter name.
        """
        P = lmfit.Parameters()
        for p in self.model.params:
            if p.name in self.fixed:
                continue
            v = float(np.clip(start.get(p.name, p.value), p.min, p.max))
            P.add(p.name, value=v, min=p.min, max=p.max, vary=p.vary)
        return P

    def _at_bound(self, params) -> list[str]:
        """Varied dashpot-law parameters that ended on a bound (within 0.1 %)."""
        law = set(self.model.role_params("law"))
        out = []
        for k, p in params.items():
            if not p.vary or k not in law:
                continue
            if math.isclose(p.value, p.min, rel_tol=1e-3) or math.isclose(p.value, p.max,
                                                                          rel_tol=1e-3):
                out.append(k)
        return out

    def fit(self, starts: list[dict[str, float]], method_note: str = "",
            progress: bool = True, max_nfev: int = 1000, polish: bool = True,
            bound_restarts: bool = False) -> FitResult:
        """Fit from the best of ``starts``.  ``bound_restarts``: when a law coefficient ends
        on its bound, start again with it three times larger and smaller (for starts read off
        the data, which may sit on the wrong side of a valley).

        Parameters
        ----------
        starts : list of dict
            Candidate starting values (SI).
        method_note : str
            Words added to the result's method.
        progress : bool
            Show progress.
        max_nfev : int
            Most objective evaluations per local fit.
        polish : bool
            Fit once more at a finer internal step when the solution asks for one.
        bound_restarts : bool
            Restart from law coefficients three times off a bound they ended on.
        """
        t0 = time.perf_counter()
        self._progress = Progress(f"fitting {self.model.name}") if progress else None
        best = None
        # the internal step is fixed for the whole fit: the most demanding start's
        # (with a margin: starting values tend to overestimate c2 and underestimate k_s)
        if not self._given_h:
            self.h_max = 0.6 * min(internal_step(self.model.compile(
                {**self.model.defaults(), **s, **self.fixed})) for s in starts)
            if self.model.compile(self.model.defaults()).p[K_MASS] > 0.0:
                # the trapezoidal rule of a model with an internal mass: at most 5 ms
                self.h_max = min(max(self.h_max, H_FLOOR), 0.005)
        # (massless models are integrated exactly: their step is the valves', or none); the
        # position by-pass's stroke per sub-step likewise fixed (x_width is held by default)
        self.dx_max = min(internal_stroke(self.model.compile(
            {**self.model.defaults(), **s, **self.fixed})) for s in starts)
        costs = []
        for s in starts:
            P = self.make_params(s)
            r = self.residual(P)
            costs.append(float(r @ r))
        order = np.argsort(costs)
        # the best-scoring start is fitted; the runner-up too when it scored close to it
        runs = [starts[order[0]]]
        if len(starts) > 1 and costs[order[1]] < 1.5 * costs[order[0]]:
            runs.append(starts[order[1]])
        for s in runs:
            res, mini = self._minimize(self.make_params(s), max_nfev)
            if best is None or res.chisqr < best.chisqr:
                best, self.minimizer, best_start = res, mini, s
        # a law coefficient driven onto its bound is often a valley the path fell into, not
        # the data's answer (on the FSAE dyno the same start, the data changed in their 14th
        # digit, found 9.1 % on one side and 10.5 % with c2 on its bound on the other): the
        # start again with those parameters three times larger and smaller, the best kept
        onb = self._at_bound(best.params) if bound_restarts else []
        for factor in ((3.0, 1.0 / 3.0) if onb else ()):
            s2 = {**best_start, **{k: best_start.get(k, self.model.params[k].value) * factor
                                   for k in onb}}
            res, mini = self._minimize(self.make_params(s2), max_nfev)
            if res.chisqr < best.chisqr:
                best, self.minimizer = res, mini
                method_note = (method_note + "; " if method_note else "") + (
                    f"restarted with {', '.join(onb)} x{factor:.3g} (it had ended on its bound)")
        # the step the final parameters ask for
        final = {**self.fixed, **{k: p.value for k, p in best.params.items()}}
        need = max(internal_step(self.model.compile(final)), H_FLOOR)
        polished = False
        if polish and not self._given_h and need < 0.8 * self.h_max:
            self.h_max = need
            best, self.minimizer = self._minimize(best.params, max_nfev)
            polished = True
        if self._progress is not None:
            self._progress.done()
        method = (f"lmfit least_squares (trust-region reflective), {len(starts)} start(s) "
                  f"scored, best {len(runs)} run" + (" + polish at a finer step" if polished
                                                     else "") + (f"; {method_note}" if method_note
                                                                 else ""))
        return self._result(best, method, time.perf_counter() - t0)

    def _result(self, res, method: str, elapsed: float) -> FitResult:
        return fit_result(self, res, method, elapsed)

    def close(self) -> None:
        """Release the worker threads (the fitter still works, single-threaded)."""
        if self._pool is not None:
            self._pool.shutdown()
            self._pool = None



def _lag1(parts: list[np.ndarray]) -> float:
    num = den = 0.0
    for r in parts:
        if len(r) > 2:
            num += float(r[1:] @ r[:-1])
            den += float(r @ r)
    return num / den if den > 0 else 0.0


def _hint(a: str, b: str) -> str:
    names = {a, b}
    if names & {"k_s", "k_t", "k_c"}:
        return ("add small-amplitude tests at frequencies around the corner frequency "
                "k_s / (2 pi c) to separate stiffness and damping")
    if any("knee" in n or n.startswith("c2") for n in names):
        return "add tests at peak velocities above and below the blow-off knee"
    if names & {"t_open", "force_ratio"}:
        return "add slow long strokes of different duration at the same speed"
    if "x_h" in names:
        return "add strokes just above and below the by-pass position"
    return "add tests that excite the two effects differently"


def unidentified(res, rel: float = 1e-7) -> list[str]:
    """The fitted parameters the residual does not see at the solution: those that make up
    the near-null right singular vectors of the Jacobian, each column scaled by its
    parameter's value (relative sensitivities, so units do not matter).  A singular value
    under ``rel`` times the largest counts as null; a parameter is named when it carries
    more than a tenth of such a vector.  Empty when the Jacobian is not known.

    Parameters
    ----------
    res : lmfit MinimizerResult
        The fit, with its Jacobian when known.
    rel : float
        Relative singular-value threshold.
    """
    jac = getattr(res, "jac", None)
    names = list(getattr(res, "var_names", []) or [])
    if jac is None or not names or np.ndim(jac) != 2 or np.shape(jac)[1] != len(names):
        return []
    scale = np.array([max(abs(res.params[n].value), 1e-12) if n in res.params else 1.0
                      for n in names])
    J = np.asarray(jac, dtype=float) * scale
    if not np.all(np.isfinite(J)):
        return []
    _, sv, vt = np.linalg.svd(J, full_matrices=False)
    if not len(sv) or sv[0] <= 0.0:
        return list(names)
    out: list[str] = []
    for k in np.flatnonzero(sv < rel * sv[0]):
        for i in np.flatnonzero(vt[k] ** 2 > 0.1):
            if names[i] not in out:
                out.append(names[i])
    # a column of zeros (a parameter with no effect at all) has a zero singular value too
    return out


#: the two slopes of a bilinear law closer than this (relative to the larger, or within two
#: standard errors of their difference) make the law linear on that side: its knee is then
#: not identified whatever path the fit took (any knee fits as well)
SLOPES_EQUAL_REL = 0.02


def identifiability_warnings(model, values, tests, stderr=None) -> list[Note]:
    """Warnings about parameters these tests cannot identify: a knee velocity
    beyond the fastest test's peak speed (the slope above it unseen), a knee between two equal
    slopes (c1 = c2 within :data:`SLOPES_EQUAL_REL` or two standard errors: the law is linear on
    that side and any knee fits), a series stiffness from a
    single frequency or from tests far below the corner frequency k_s / (2 pi c) [Hz], a
    by-pass opening time t_open [s] not bracketed by the tests' half-periods, a by-pass
    position x_h [m] not bracketed by their amplitudes.

    Parameters
    ----------
    model : DamperModel
        The fitted model.
    values : dict
        The fitted values (SI).
    tests : list of FitTest
        The prepared tests (their peak speeds [m/s] and frequencies [Hz]).
    stderr : dict, optional
        The fitted parameters' standard errors (None where not estimated).
    """
    out = []
    stderr = stderr or {}
    # a knee beyond the fastest test: the slope above it sees no data
    vmax = max((ft.velocity for ft in tests), default=0.0)
    for side in ("rebound", "compression"):
        vk = values.get(f"v_knee_{side}")
        if vk is not None and vmax > 0.0 and vk > vmax and f"c2_{side}" in values:
            out.append(Note("fit.not_identified",
                            f"v_knee_{side} = {vk * 1e3:.4g} mm/s is beyond the fastest test's peak "
                            f"speed ({vmax * 1e3:.4g} mm/s): c2_{side} is not identified by these "
                            "tests (it is the slope above the knee)"))
            continue
        c1, c2 = values.get(f"c1_{side}"), values.get(f"c2_{side}")
        if vk is None or c1 is None or c2 is None:
            continue
        s1, s2 = stderr.get(f"c1_{side}"), stderr.get(f"c2_{side}")
        slopes = f"c1_{side} = {c1 / 1e3:.4g} and c2_{side} = {c2 / 1e3:.4g} kN s/m"
        knee = f"v_knee_{side} ({vk * 1e3:.4g} mm/s) is not identified by these tests"
        if abs(c1 - c2) <= SLOPES_EQUAL_REL * max(abs(c1), abs(c2)):
            out.append(Note("fit.not_identified",
                            f"{slopes} are equal: the law is linear on the {side} side and "
                            f"{knee} (any knee fits as well)"))
        elif s1 is not None and s2 is not None and abs(c1 - c2) <= 2.0 * math.hypot(s1, s2):
            out.append(Note("fit.not_identified",
                            f"{slopes} differ by less than two standard errors of their "
                            f"difference ({2.0 * math.hypot(s1, s2) / 1e3:.3g} kN s/m): these "
                            f"tests do not show a knee on the {side} side, and {knee}"))
    freqs = sorted({round(ft.frequency, 3) for ft in tests})
    series = model.has("series_stiffness") or model.has("stiffness_asymmetry")
    if series and len(freqs) < 2:
        out.append(Note("fit.single_frequency",
                        "one test frequency only: the series stiffness is not identifiable (it "
                        "needs tests whose frequencies bracket the corner frequency k_s / (2 pi c))"))
    elif series:
        k = values.get("k_s", values.get("k_t", values.get("k")))
        c = values.get("c1_rebound", values.get("c"))
        if k and c:
            fc = k / (2 * math.pi * c)
            if max(freqs) < 0.1 * fc:
                out.append(Note("fit.not_identified",
                                f"the fastest test ({max(freqs):g} Hz) is far below the corner "
                                f"frequency k_s / (2 pi c1) = {fc:.3g} Hz: k_s is poorly identified"))
    if model.has("fsd_bypass"):
        halves = [0.5 / ft.frequency for ft in tests]
        t_open = values.get("t_open", 0.0)
        if not (min(halves) < t_open < max(halves)):
            out.append(Note("fit.not_identified",
                            f"no test has half-periods on both sides of t_open = {t_open:.3g} s: the "
                            "by-pass threshold is not bracketed"))
    if model.has("position_bypass"):
        amps = [ft.amplitude for ft in tests]
        xh = values.get("x_h", 0.0)
        if not (min(amps) < xh < max(amps)):
            out.append(Note("fit.not_identified",
                            f"no tests on both sides of x_h = {xh * 1e3:.3g} mm"))
    return out




def lower_knees(model: models.DamperModel, start: dict[str, float],
                fixed: dict[str, float] | None) -> dict[str, float] | None:
    """``start`` with every free knee velocity three times lower (clipped to its bounds), or
    None when the model has no free knee.

    Parameters
    ----------
    model : DamperModel
    start : dict
        Starting values (SI).
    fixed : dict or None
        Parameters held.

    Returns
    -------
    dict or None
    """
    knees = [p for p in model.params if p.name.startswith("v_knee") and p.name in start
             and p.name not in (fixed or {}) and p.vary]
    if not knees:
        return None
    return {**start, **{p.name: float(np.clip(start[p.name] / 3.0, p.min, p.max))
                        for p in knees}}


@on_one_blas_thread
def identify(campaign: Campaign | Prepared, /, model="maxwell",
             options: FitOptions | None = None, **overrides) -> FitResult:
    """Fit ``model`` to every test of ``campaign`` (see module docstring).

    Models with a valve (FSD or position by-pass) are fitted in stages: (a) the model without
    its valves, from starting values read off the data; (b) the valve parameters alone, the
    rest held, from a grid of threshold starts (each a short two-parameter fit); (c) all
    parameters together from the best of (b).

    Parameters
    ----------
    campaign : Campaign or Prepared
        The tests to fit: a conditioned campaign (prepared here), or the campaign already
        prepared by :func:`prepare` (used as it is when prepared at ``points_per_cycle``: a
        caller that fits the same tests many times prepares them once).
    model : str or DamperModel
        The damper model.
    options : FitOptions, optional
        How to fit (:class:`~dampfit.fitting.fitoptions.FitOptions`: samples per cycle,
        load-cell offsets, starting and fixed values, progress, threads, tolerance, the knee
        restart).
    **overrides
        Its fields to change (``progress=False``, ``fixed={"k_s": 2e7}``).

    Returns
    -------
    FitResult

    Examples
    --------
    A Maxwell damper (20 MN/m in series with 200 kN s/m) run on the virtual bench at two
    strokes and two frequencies, with noise and a load-cell offset, fitted back:

    >>> from dampfit.bench import virtual
    >>> from dampfit.bench.plan import Plan
    >>> from dampfit.bench.presets import from_lists
    >>> from dampfit.fitting.identify import identify
    >>> p = from_lists(amplitudes_mm=[5, 10], frequencies_hz=[1.0, 2.0], name="doc")
    >>> run = virtual.run_plan(Plan(p.name, p.tests, pause=1.0, sample_rate=200.0),
    ...                        "maxwell+linear", {"k_s": 20e6, "c": 2e5}, virtual.DAQ(seed=1))
    >>> res = identify(run.campaign, "maxwell+linear", progress=False)
    >>> round(res.values["c"] / 1e3), round(res.values["k_s"] / 1e6, 1)
    (200, 20.0)
    """
    o = FitOptions.of(options, **overrides)
    points_per_cycle, offsets, start, fixed = o.points_per_cycle, o.offsets, o.start, o.fixed
    progress, threads, ftol, knee_restart = o.progress, o.threads, o.ftol, o.knee_restart
    m = models.get_model(model)
    tests = as_prepared(campaign, points_per_cycle)
    base = {**m.defaults(), **starting_values(m, tests), **(start or {})}
    valves = valve_names(m)
    t0 = time.perf_counter()
    if not valves or (start and {"t_open", "x_h"} & set(start)):
        return _fit_direct(m, tests, base, start, fixed, progress, knee_restart,
                           offsets=offsets, threads=threads, ftol=ftol)
    # (a) without the valves
    plain_elems = [e for e in m.elements if e.role != "valve"]
    plain = models.DamperModel(plain_elems, m.name.split("+")[0] + "-novalve")
    pf = Fitter(plain, tests, offsets=offsets, fixed={k: v for k, v in (fixed or {}).items()
                                                      if k in plain.params}, threads=threads,
                ftol=ftol)
    try:
        # a crutch stage: no polish at the finer step its (valve-mimicking) values may ask for
        a = pf.fit([{k: v for k, v in base.items() if k in plain.params}], progress=progress,
                   polish=False, max_nfev=120)
    finally:
        pf.close()
    stage = {**base, **a.values}
    # a valve's effect is mimicked by the plain model by running a branch onto its bound
    # (c2 -> 0 for a by-pass): such values go back to the data's starting values
    for k in a.values:
        prm = plain.params[k]
        if k in base and (math.isclose(a.values[k], prm.min, rel_tol=1e-3) or
                          math.isclose(a.values[k], prm.max, rel_tol=1e-3)):
            stage[k] = base[k]
    # (b) valve parameters alone, from a grid of starts
    held = {k: v for k, v in stage.items() if k not in valves and k in m.params}
    grid = valve_starts(m, stage)
    vf = Fitter(m, tests, offsets=offsets, fixed={**held, **(fixed or {})}, threads=threads,
                ftol=ftol,
                h_max=max(0.6 * min(internal_step(m.compile({**stage, **g})) for g in grid),
                          H_FLOOR))
    best = None
    with vf:
        scored = []
        for g in grid:
            P = vf.make_params(g)
            r = vf.residual(P)
            scored.append((float(r @ r), g))
        scored.sort(key=lambda kv: kv[0])
        for _, g in scored[:2]:
            res = lmfit.minimize(vf.residual, vf.make_params(g), method="least_squares",
                                 max_nfev=60, x_scale="jac", ftol=ftol)
            if best is None or res.chisqr < best.chisqr:
                best = res
    stage.update({k: p.value for k, p in best.params.items()})
    # (c) everything together
    fitter = Fitter(m, tests, offsets=offsets, fixed=fixed, threads=threads, ftol=ftol)
    try:
        note = (f"staged: (a) {plain.name.replace('-novalve', '')} without valves, (b) valve "
                f"parameters alone from {len(grid)} threshold starts, (c) joint fit; starting "
                "values from the data")
        out = fitter.fit([stage], note, progress=progress)
        out.nfev += a.nfev + vf.nfev
        out.elapsed_s = time.perf_counter() - t0
        return out
    finally:
        fitter.close()


def _fit_direct(m, tests, base, start, fixed, progress, knee_restart, **fitter_kw) -> FitResult:
    """A model without valves (or with their thresholds given) fitted in one stage from
    ``base``; with ``knee_restart`` also from knees three times lower (:func:`identify`).
    ``fitter_kw``: the :class:`Fitter`'s offsets, threads and ftol."""
    fitter = Fitter(m, tests, fixed=fixed, **fitter_kw)
    try:
        res = fitter.fit([base], "starting values from the data (F-v points, K* of the "
                         "fastest test)", progress=progress, bound_restarts=not start)
        low = lower_knees(m, base, fixed) if knee_restart and not start else None
        if low is not None:
            # the knee read off the data is a start, not a measurement: from the same
            # start the fit's path can end in another valley when the data change in their
            # 15th digit (the FSAE heat-gun record t2: 5.38 % or 5.10 %); the same fit
            # from knees three times lower, kept when it is clearly better (a cost lower
            # by KNEE_RESTART_GAIN: not a valley of the noise)
            r2 = fitter.fit([low], "starting values from the data with the knees / 3 "
                            "(a second start)", progress=progress, bound_restarts=True)
            if r2.metrics["cost"] < (1.0 - KNEE_RESTART_GAIN) * res.metrics["cost"]:
                res = r2
        return res
    finally:
        fitter.close()


def _uncertainties(fitter, res):
    """A fit's values, simulated forces, residual parts, profiled offsets, standard errors
    (inflated for the residual's lag-1 autocorrelation), correlations and what they say
    (warnings), and the inflation factor."""
    values = {**fitter.fixed, **{k: p.value for k, p in res.params.items()}}
    sims, parts, offs = fitter.residual_parts(values)
    warnings = []
    # autocorrelation-aware standard errors
    r_all = np.concatenate([p * ft.weight for p, ft in zip(parts, fitter.tests)])
    rho = _lag1(parts)
    infl = math.sqrt((1 + rho) / max(1 - rho, 1e-3)) if rho > 0 else 1.0
    stderr, correl = {}, {}
    for k, p in res.params.items():
        stderr[k] = None if (p.stderr is None or not p.vary) else float(p.stderr) * infl
        if p.correl:
            for k2, c in p.correl.items():
                correl[tuple(sorted((k, k2)))] = float(c)
    if not res.errorbars:
        names = unidentified(res)
        warnings.append(Note("fit.singular", "standard errors could not be estimated "
                             "(singular Jacobian): "
                        + (f"{', '.join(names)} not identified by these tests (the "
                           "directions of parameter space the residual does not see)"
                           if names else
                           "some parameters are not identified by these tests")))
    for (a, b), c in sorted(correl.items(), key=lambda kv: -abs(kv[1])):
        if abs(c) > 0.95:
            warnings.append(Note("fit.not_identified",
                                 f"{a} and {b} are correlated (rho = {c:+.3f}): not "
                                 f"identified separately by these tests; {_hint(a, b)}"))
    for k, p in res.params.items():
        if p.vary and (math.isclose(p.value, p.min, rel_tol=1e-6, abs_tol=1e-12)
                       or math.isclose(p.value, p.max, rel_tol=1e-6)):
            warnings.append(Note("fit.on_bound",
                                 f"{k} ended on its bound ({p.value:g}): the data push it "
                                 "out of the physical range, or it is not identified"))
    return values, sims, parts, offs, r_all, rho, infl, stderr, correl, warnings


def _per_test(fitter, sims, parts, offs, infl):
    """Per test its errors (the JSON's ``metrics.per_test``), the offsets' standard errors
    and the sums of squares of the residual and of the measured force."""
    per_test, ss_res, ss_tot = [], 0.0, 0.0
    off_err = {}
    for ft, s, _part in zip(fitter.tests, sims, parts):
        meas = ft.force[ft.mask]
        sim = s[ft.mask] + offs.get(ft.name, 0.0)
        e = sim - meas
        rmse = float(np.sqrt(np.mean(e ** 2)))
        nr = rmse / ft.rms
        nr_std = rmse / float(np.std(meas))
        ss_res += float(e @ e)
        ss_tot += float(((meas - meas.mean()) ** 2).sum())
        pk_m = float(np.max(np.abs(meas)))
        pk_s = float(np.max(np.abs(sim)))
        xm = ft.x[ft.mask]
        e_m = loop_work(xm, meas)
        e_s = loop_work(xm, sim)
        off_err[ft.name] = float(np.std(e) * infl / math.sqrt(len(e)))
        per_test.append({"name": ft.name, "file": ft.source, "nrmse": nr,
                         "nrmse_std": nr_std, "rmse_n": rmse,
                         "peak_force_error": (pk_s - pk_m) / pk_m,
                         "energy_error": (e_s - e_m) / e_m if e_m else None,
                         "offset_n": offs.get(ft.name, 0.0),
                         "frequency_hz": ft.frequency, "amplitude_mm": ft.amplitude * 1e3,
                         "velocity_mms": ft.velocity * 1e3})
    return per_test, off_err, ss_res, ss_tot


def fit_result(fitter, res, method: str, elapsed: float) -> FitResult:
    """The :class:`FitResult` of a fitter's lmfit result: values, standard errors,
    correlations, metrics per test and overall, and what the fit says of itself.

    Parameters
    ----------
    fitter : Fitter
        The fitter that ran the fit.
    res : lmfit.minimizer.MinimizerResult
        Its result.
    method : str
        The method in words.
    elapsed : float
        Its time [s].

    Returns
    -------
    FitResult
    """
    values, sims, parts, offs, r_all, rho, infl, stderr, correl, warnings = \
        _uncertainties(fitter, res)
    per_test, off_err, ss_res, ss_tot = _per_test(fitter, sims, parts, offs, infl)
    nrmse = float(np.sqrt(np.mean([p["nrmse"] ** 2 for p in per_test])))
    # one test the model meets far worse than the others: another damper, another setting
    # or a bad file among good ones (the campaign is fitted as one damper)
    if len(per_test) >= 3:
        med = float(np.median([p["nrmse"] for p in per_test]))
        for p in sorted(per_test, key=lambda r: -r["nrmse"]):   # the worst first
            if p["nrmse"] > max(3.0 * med, 0.05):
                warnings.append(Note(
                    "fit.test_outlier",
                    f"{p['name']} is met far worse than the other tests (NRMSE "
                    f"{100 * p['nrmse']:.3g} % against a median {100 * med:.3g} %): another "
                    f"damper or setting, a bad file ({p['file']}), or an effect only it "
                    "shows; the parameters are a compromise with it"))
    metrics = {"nrmse": nrmse,
               "nrmse_std": float(np.sqrt(np.mean([p["nrmse_std"] ** 2 for p in per_test]))),
               "r2": 1.0 - ss_res / ss_tot if ss_tot else None,
               "cost": float(r_all @ r_all), "residual_lag1_autocorrelation": rho,
               "stderr_inflation": infl}
    converged = bool(res.success) and bool(np.isfinite(res.chisqr))
    if not converged:
        warnings.append(Note("fit.not_converged", f"the fit did not converge: {res.message}"))
    warnings += identifiability_warnings(fitter.model, values, fitter.tests, stderr)
    return FitResult(model=fitter.model, values=values, stderr=stderr, offsets=offs,
                     offset_stderr=off_err, correl=correl, metrics=metrics,
                     per_test=per_test, warnings=warnings, converged=converged,
                     message=str(res.message), method=method, nfev=fitter.nfev,
                     elapsed_s=elapsed, h_max=fitter.h_max, sims=sims, tests=fitter.tests,
                     lmfit_result=res, offsets_mode=fitter.offsets, fixed=dict(fitter.fixed),
                     fitter_class=type(fitter))
