r"""Simulation front end: batch ``simulate`` and the co-simulation :class:`Stepper`.

``simulate(model, params, t, x)`` returns the force [N] for an imposed displacement history x [m]
at sample times t [s] (any, even non-uniform, strictly increasing).  The measurement-chain terms
of the model (moving mass, load-cell offset, channel delay) are applied after the damper:

    F_meas(t) = F_damper(t - delay) + mass * x''(t - delay) + offset

The :class:`Stepper` advances the damper alone (no measurement terms: those belong to the bench,
not to the vehicle model) one communication step at a time, with exactly the arithmetic of the
batch run, so that ``step()`` at 1 kHz reproduces ``simulate()`` on the same samples.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from collections.abc import Mapping

import numpy as np

from dampfit.common.overrides import Overridable
from dampfit.models import kernel as K
from dampfit.models.compose import DamperModel, get_model
from dampfit.models.elements import KernelSpec
from dampfit.models.params import ModelError


H_EXACT = math.inf  # the exact scheme needs no sub-step of its own; valves set one
# the valve lag's sub-step is a third of its time constant, but never below this [s]: the lag
# is integrated exactly for a target moving linearly over a sub-step (kernel._lag), so a
# sub-step longer than tau only has to follow the target, which moves on the test's time
# scale, not the valve's.  Measured on the independent bench's campaign (0.1-15 Hz, 100
# points per cycle; worst test's RMS force error against a step of tau / 30): 7.6e-5 at
# tau = 0.1 ms with an evaluation 12 times cheaper than at tau / 3, 7.9e-5 at 1 ms; at 3 ms,
# where the floor does not act, the sample interval alone gives 2.3e-4.  As tau -> 0 the
# model still tends to the law without lag (tests/models/test_valve_lag.py: the floor adds
# 5e-4 of the peak force at a stiff knee, 1 kHz samples).  A fit that drives tau to its
# lower bound (no lag in the data) no longer pays for sub-steps of 33 us.
H_LAG_MIN = 5e-4


def quasi_static_force(spec: KernelSpec, v) -> np.ndarray:
    """The dissipative force [N] at piston velocities v [m/s] with the valves closed and at the
    reference temperature: the dashpot law plus the dry friction, exactly as the kernel has
    them (law table, friction sigmoid or ramp, a level per direction); a Bouc-Wen element adds
    its yield force (its level in a long stroke through mid-position), LuGre its Stribeck level
    g(v) sign v (sliding, the bristles settled), Spencer's MR model its
    force over a stroke, c1 (c0 v + alpha z_y sign v) / (c0 + c1)."""
    from dampfit.models.laws import coulomb_friction

    v = np.asarray(v, dtype=float)
    law = K.LAW_FORCES[spec.law_type]
    f = law(np.ascontiguousarray(v.ravel(), dtype=float), spec.law_params).reshape(v.shape)
    p = spec.p
    if p[K.P_FC] or p[K.P_FCC]:
        f = f + coulomb_friction(v, p[K.P_FC], p[K.P_VEPS], p[K.P_FCC], p[K.P_FRAMP] > 0)
    if p[K.P_BW] > 0:
        f = f + np.sign(v) * bouc_wen_yield_force(spec)
    if p[K.P_LG] > 0:
        # LuGre sliding: the bristles at their steady deflection, F = g(v) sign v (Stribeck)
        e = np.exp(-(v / p[K.P_LGVS]) ** 2)
        g = p[K.P_LGFC] + (p[K.P_LGFS] - p[K.P_LGFC]) * e
        if p[K.P_LGAS] > 0:
            g = np.where(v < 0, p[K.P_LGFCC] + (p[K.P_LGFSC] - p[K.P_LGFCC]) * e, g)
        f = f + np.sign(v) * g
    if p[K.P_SP] > 0:
        # Spencer's model over a stroke (k0 w small against the rest: k0 lets the force relax
        # to c1 v only over (c0 + c1) / k0, seconds): z at z_y, (c0 + c1) y' = alpha z_y + c0 v
        zy = (p[K.P_SPA] / (p[K.P_SPG] * (1.0 + p[K.P_SPBR]))) ** (1.0 / p[K.P_SPN])
        c0, c1 = p[K.P_SPC0], p[K.P_SPC1]
        f = f + c1 * (c0 * v + np.sign(v) * p[K.P_SPAL] * zy) / (c0 + c1)
    return f


def bouc_wen_yield_force(spec: KernelSpec) -> float:
    """The force [N] the Bouc-Wen element settles at in a long monotone stroke through x = 0:
    (1 - alpha) k z_y with z_y = (A / (beta + gamma))^(1/n) (0 without the element)."""
    p = spec.p
    if not p[K.P_BW] > 0:
        return 0.0
    zy = (p[K.P_BWA] / (p[K.P_BWB] * (1.0 + p[K.P_BWG]))) ** (1.0 / p[K.P_BWN])  # P_BWG: gamma/beta
    return float((1.0 - p[K.P_BWAL]) * p[K.P_BWK] * zy)


def internal_step(spec: KernelSpec, accuracy: float = 1.0) -> float:
    """Largest internal sub-step [s] for a compiled model.

    Massless models are integrated exactly on each linear piece of the law and the spring
    (:func:`dampfit.models.kernel._exact_substep`): their step is set by what is *not* exact — the
    valve states, held over a sub-step and corrected at its end — never by the stiffness: a
    tenth of the FSD valve's time constant (taken only while the valve moves or the piston
    reverses: kernel.FSD_SETTLED), a third of the valve lag's (but at least
    ``H_LAG_MIN``, 0.5 ms: the lag is exact over a sub-step for a linearly moving target, and
    the target moves on the test's time scale); without valves none
    (one step per sample: the temperature, input or thermal mass, moves on time scales of
    seconds to minutes).  The position valve is resolved in stroke, not in time
    (:func:`internal_stroke`).  With an internal mass the implicit
    trapezoidal rule resolves the mass-spring period (1/20 of 2 pi sqrt(m / k)) and the time
    constant c_min / k (and the valve lag as above).  Rigid models: none, but Spencer's MR
    model (:data:`dampfit.models.kernel.SP_H`, 1 ms: its L-stable scheme needs no step set by
    its stiffness).
    ``accuracy = 0.5`` halves the step.
    """
    if spec.rigid:
        # Spencer's MR model: its TR-BDF2 sub-step, a fixed time (never the stiffness)
        return accuracy * K.SP_H if spec.p[K.P_SP] > 0 else math.inf
    p = spec.p
    if p[K.P_MASS] == 0.0:
        h = H_EXACT
        if p[K.P_FSD] > 0:
            h = min(h, 0.1 * p[K.P_TAUV])
        if p[K.P_TAUL] > 0:
            h = min(h, max(p[K.P_TAUL] / 3.0, H_LAG_MIN))
        return accuracy * h
    k = max(p[K.P_KT], p[K.P_KC]) + max(p[K.P_KPAR], 0.0)
    tau = spec.law_min_slope * spec.min_scale / k
    h = min(tau, 2.0 * math.pi * math.sqrt(p[K.P_MASS] / k) / 20.0)
    if p[K.P_TAUL] > 0:
        h = min(h, max(p[K.P_TAUL] / 3.0, H_LAG_MIN))
    return accuracy * h


def internal_stroke(spec: KernelSpec, accuracy: float = 1.0) -> float:
    """Largest input stroke [m] of an internal sub-step for a compiled model.

    The position by-pass's opening is a function of the piston position (a smoothstep over
    its ramp width x_width): a sub-step moves the input by at most x_width / 24, so the
    opening, taken at the middle of the piston's travel in the sub-step (the midpoint rule,
    kernel._valves_predicted), moves by at most 1/16 of its range, at any piston speed.
    The step in time this replaces, a quarter of x_width per m/s, cut a 0.1 Hz test into
    hundreds of sub-steps per sample over which the piston hardly moved, and under-resolved
    a test faster than 1 m/s.  Sample intervals over which the piston cannot reach the ramp
    (its opening exactly 0 or 1) are not cut (kernel._pos_dxinv).  Without the by-pass: none
    (inf).  ``accuracy = 0.5`` halves it.
    """
    if spec.rigid or spec.p[K.P_POS] <= 0:
        return math.inf
    return accuracy * spec.p[K.P_XW] / 24.0


def _inv(h: float) -> float:
    return 0.0 if math.isinf(h) else 1.0 / h


def _check_control(t, control):
    """The commanded control input per sample (A or V), checked: (array, True), or a dummy
    and False when there is none."""
    if control is None:
        return np.zeros(1), False
    u = np.array(np.broadcast_to(np.asarray(control, dtype=float), t.shape), order="C")
    if not np.all(np.isfinite(u)):
        bad = int(np.argmax(~np.isfinite(u)))
        raise ModelError(f"non-finite control input at sample {bad}")
    return u, True


def _check_series(t, x, temperature):
    t = np.ascontiguousarray(t, dtype=float)
    x = np.ascontiguousarray(x, dtype=float)
    # a read-only array (a pandas column, a broadcast view) is copied: numba types it apart
    # from a writable one and would compile the kernel's entry for it a second time
    if not t.flags.writeable:
        t = t.copy()
    if not x.flags.writeable:
        x = x.copy()
    if t.ndim != 1 or x.shape != t.shape:
        raise ModelError(f"t and x must be 1-D of equal length (got {t.shape} and {x.shape})")
    if len(t) < 2:
        raise ModelError("need at least two samples to simulate")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(x))):
        bad = int(np.argmax(~(np.isfinite(t) & np.isfinite(x))))
        raise ModelError(f"non-finite time or displacement at sample {bad}")
    dt = np.diff(t)
    if np.any(dt <= 0):
        bad = int(np.argmax(dt <= 0)) + 1
        raise ModelError(f"time must increase strictly: sample {bad} at t = {t[bad]!r} s")
    if temperature is None:
        return t, x, np.zeros(1), False
    # a copy (np.array): broadcast_to gives a read-only view, which numba types (and
    # compiles the kernel for) apart from a writable array
    T = np.array(np.broadcast_to(np.asarray(temperature, dtype=float), t.shape), order="C")
    if not np.all(np.isfinite(T)) or np.any(T <= 0):
        raise ModelError("temperature must be finite and in kelvin (> 0)")
    return t, x, T, True


class Series:
    """A checked input series for :func:`simulate_compiled`: time t [s] (strictly increasing),
    displacement x [m], optional oil temperature [K] (scalar or per sample); contiguous
    float arrays.  Checked once, simulated many times (a fit's tests).

    Parameters
    ----------
    t, x : array_like
        Time [s] and displacement [m], 1-D of equal length.
    temperature : float or array_like, optional
        Oil temperature [K] for thermal_fade.
    control : float or array_like, optional
        The commanded control input (a coil current [A] or a voltage [V]; scalar or per
        sample, linear between samples) of a model whose parameters follow it (Spencer's
        model with its input laws); None: 0.

    Raises
    ------
    ModelError
        On arrays of other shapes, non-finite values, time not increasing, or a temperature
        not in kelvin.
    """

    __slots__ = ("T", "U", "has_t", "has_u", "t", "x")

    def __init__(self, t, x, temperature=None, control=None):
        self.t, self.x, self.T, self.has_t = _check_series(t, x, temperature)
        self.U, self.has_u = _check_control(self.t, control)


def compiled(model: DamperModel | str, params: Mapping[str, float] | None,
             accuracy: float = 1.0, h_max: float | None = None,
             dx_max: float | None = None) -> KernelSpec:
    """The model compiled at ``params`` with its internal sub-step set (as :func:`simulate`
    sets it), for :func:`simulate_compiled`: one compilation for many series.

    Parameters
    ----------
    model : DamperModel or str
        The model.
    params : mapping of str to float or None
        Parameter values by name (SI); missing ones take the defaults.
    accuracy, h_max, dx_max : float
        As for :func:`simulate`.
    """
    spec = get_model(model).compile(params)
    spec.p[K.P_HINV] = 1.0 / (internal_step(spec, accuracy) if h_max is None else h_max)
    spec.p[K.P_DXINV] = _inv(internal_stroke(spec, accuracy) if dx_max is None else dx_max)
    return spec


def simulate_compiled(spec: KernelSpec, series: Series, acceleration=None,
                      command=None) -> np.ndarray:
    """The measured force [N] of a compiled model (:func:`compiled`) for a checked series:
    :func:`simulate` without compiling or checking again.  The spec is only read, so threads
    may share it.

    Parameters
    ----------
    spec : KernelSpec
        The compiled model with its sub-step set.
    series : Series
        The input.
    acceleration : array_like, optional
        x'' [m/s^2] for the measurement chain's moving mass (as for :func:`simulate`).
    command : float or array_like, optional
        The force command [N] of a model with an actuator (as for :func:`simulate`).
    """
    force = np.empty_like(series.t)
    K.simulate_kernel(series.t, series.x, series.T, series.has_t, series.U, series.has_u, spec.p,
                      spec.law_params, force, _NO_RECORD, False)
    fa = actuator_force(spec, series.t, series.x, command)
    if fa is not None:
        force = force + fa
    return apply_measurement(spec, series.t, series.x, force, acceleration)


_NO_RECORD = np.empty((1, K.NREC))


def derivative(t: np.ndarray, y: np.ndarray, order: int = 1) -> np.ndarray:
    """First or second derivative on a (non-uniform) grid, second-order central differences."""
    d = np.gradient(y, t, edge_order=2)
    return d if order == 1 else np.gradient(d, t, edge_order=2)


@dataclass
class SimResult:
    """Force and internal states of one simulation (SI units)."""

    t: np.ndarray
    force: np.ndarray            # measured force incl. measurement-chain terms [N]
    damper_force: np.ndarray     # damper force alone [N]
    piston_displacement: np.ndarray  # x_d [m]
    piston_velocity: np.ndarray  # x_d' [m/s]
    fsd_opening: np.ndarray      # FSD by-pass opening, 0 closed .. 1 open
    position_opening: np.ndarray  # position by-pass opening, 0 .. 1
    temperature: np.ndarray      # oil temperature used by the law [K]
    reservoir: np.ndarray        # FSD reservoir fraction emptied (>= 1: empty)
    hysteretic: np.ndarray | None = None  # Bouc-Wen z [m] (zero without bouc_wen)
    actuator_force: np.ndarray | None = None  # F_a [N] of an actuator (None without one)
    control_input: np.ndarray | None = None  # the filtered control input u (A or V)


@dataclass(frozen=True)
class SimulationOptions(Overridable):
    """What a simulation takes beside the stroke, and how it integrates (:func:`simulate`).

    Attributes
    ----------
    temperature : float, array_like or None
        Oil temperature [K] (scalar or per sample) for ``thermal_fade``.
    acceleration : array_like or None
        x'' [m/s^2] for the moving mass of the measurement chain, when a smoothed one is
        known (a measured x differentiated twice is mostly noise: a fit would then shrink the
        mass, as in any errors-in-variables regression); by default x differentiated twice.
    command : float, array_like or None
        The force command F_cmd [N] of a model with an ``actuator`` (scalar or per sample,
        linear between samples; default 0: the passive damper), added after the passive
        kernel (:mod:`dampfit.models.actuator`).
    control : float, array_like or None
        The commanded control input (coil current [A] or voltage [V]; scalar or per sample,
        linear between samples) of Spencer's model with its input laws (``alpha_b_sp``,
        ``c0_b_sp``, ``c1_b_sp``, the filter ``eta_sp``); None: 0.
    states : bool
        Return a :class:`SimResult` with the internal states instead of the force.
    accuracy : float
        Factor on the internal sub-step (0.5 halves it; for convergence checks).
    h_max : float or None
        A fixed largest internal sub-step [s] instead of the one derived from the parameters
        (a fitter keeps it fixed, so that the force is a smooth function of the parameters:
        sub-step counts must not jump between two nearby evaluations).
    dx_max : float or None
        Likewise a fixed largest input stroke of a sub-step [m] instead of
        :func:`internal_stroke`'s.
    """

    temperature: object = None
    acceleration: object = None
    command: object = None
    control: object = None
    states: bool = False
    accuracy: float = 1.0
    h_max: float | None = None
    dx_max: float | None = None


def simulate(model: DamperModel | str, params: Mapping[str, float] | None, t, x,
             options: SimulationOptions | None = None, **overrides):
    """Force [N] for displacement x [m] at times t [s].

    Parameters
    ----------
    model : DamperModel or str
        The damper model.
    params : mapping or None
        Parameter values by name (SI); missing ones take the model defaults.
    t, x : array_like
        Times [s] and displacement [m].
    options : SimulationOptions, optional
        The other inputs (temperature, acceleration, a force command, a control input) and
        the integration's settings (states, accuracy, the largest sub-step and stroke).
    **overrides
        Its fields to change (``temperature=T``, ``states=True``).

    Returns
    -------
    numpy.ndarray or SimResult
        The force [N] at the samples; with ``states`` a :class:`SimResult`.

    The kernel releases the GIL: tests of a campaign can be simulated in parallel threads.

    Examples
    --------
    A linear dashpot of 100 kN s/m stroked 10 mm at 1 Hz peaks at 2 pi f A c = 6283 N:

    >>> import numpy as np
    >>> from dampfit import models
    >>> t = np.linspace(0.0, 2.0, 2001)
    >>> x = 0.01 * np.sin(2 * np.pi * t)
    >>> f = models.simulate("dashpot+linear", {"c": 1e5}, t, x)
    >>> round(float(f.max()))
    6283
    """
    o = SimulationOptions.of(options, **overrides)
    acceleration, command = o.acceleration, o.command
    model = get_model(model)
    spec = compiled(model, params, o.accuracy, o.h_max, o.dx_max)
    series = Series(t, x, o.temperature, o.control)
    if not o.states:
        return simulate_compiled(spec, series, acceleration, command)
    t, x = series.t, series.x
    force = np.empty_like(t)
    rec = np.empty((len(t), K.NREC))
    K.simulate_kernel(t, x, series.T, series.has_t, series.U, series.has_u, spec.p,
                      spec.law_params, force, rec, True)
    fa = actuator_force(spec, t, x, command)
    if fa is not None:
        force = force + fa
    measured = apply_measurement(spec, t, x, force, acceleration)
    return SimResult(t=t, force=measured, damper_force=force,
                     piston_displacement=rec[:, K.REC_XD], piston_velocity=rec[:, K.REC_VD],
                     fsd_opening=rec[:, K.REC_SF], position_opening=rec[:, K.REC_SP],
                     temperature=rec[:, K.REC_T], reservoir=rec[:, K.REC_Q],
                     hysteretic=rec[:, K.REC_Z], actuator_force=fa,
                     control_input=rec[:, K.REC_U])


def actuator_force(spec: KernelSpec, t: np.ndarray, x: np.ndarray, command=None):
    """The actuator's force F_a [N] at the samples (:func:`dampfit.models.actuator.actuator_run`)
    for the command [N] (scalar or per sample; None: 0), or None for a model without an
    actuator (a command given to one raises ModelError)."""
    if not spec.has_actuator:
        if command is not None and np.any(np.asarray(command, dtype=float) != 0.0):
            raise ModelError("a force command was given, but the model has no actuator "
                             "(e.g. active_yaw or MODEL+actuator)")
        return None
    from dampfit.models.actuator import actuator_run

    # a copy (np.array): a read-only broadcast view would be compiled for apart
    cmd = np.zeros_like(t) if command is None else np.array(
        np.broadcast_to(np.asarray(command, dtype=float), t.shape), order="C")
    if not np.all(np.isfinite(cmd)):
        bad = int(np.argmax(~np.isfinite(cmd)))
        raise ModelError(f"non-finite force command at sample {bad}")
    out = np.empty_like(t)
    actuator_run(t, x, cmd, spec.act_f_max, spec.act_tau, spec.act_stroke, out)
    return out


def apply_measurement(spec: KernelSpec, t: np.ndarray, x: np.ndarray, force: np.ndarray,
                      acceleration=None):
    """Measurement chain: moving mass, channel delay, load-cell offset."""
    if spec.moving_mass == 0.0 and spec.delay == 0.0 and spec.offset == 0.0:
        return force
    out = force
    if spec.moving_mass != 0.0:
        acc = derivative(t, x, 2) if acceleration is None else acceleration
        out = out + spec.moving_mass * acc
    if spec.delay != 0.0:
        out = delayed(t, out, spec.delay)
    return out + spec.offset


def delayed(t: np.ndarray, y: np.ndarray, delay: float) -> np.ndarray:
    """y(t - delay) on the grid t: the cubic Hermite interpolant of the samples, its slopes
    the second-order differences of :func:`derivative`; held at the first (last) sample
    before (after) the record.

    Cubic, not linear: a fit's samples are 100 a cycle, and linear interpolation half a sample
    off averages two neighbours, which damps the k-th harmonic by cos(pi k / 100) (5 % at the
    10th): the delay then also smoothed the simulated force's corners, and a fit used it as a
    smoother (on the FSAE heat-gun record t1 nearly half the delay's held-out gain).  And C1 in
    ``delay``: the cost of linear interpolation is kinked at every multiple of the sample
    step, where the trust-region fit crept (999 evaluations against 146).

    Parameters
    ----------
    t : array
        Sample times [s], increasing.
    y : array
        Samples.
    delay : float
        [s]; negative: an advance.
    """
    n = len(t)
    if n < 3:
        return np.interp(t - delay, t, y)
    m = derivative(t, y)
    tq = t - delay
    i = np.clip(np.searchsorted(t, tq, side="right") - 1, 0, n - 2)
    h = t[i + 1] - t[i]
    s = np.clip((tq - t[i]) / h, 0.0, 1.0)
    s2 = s * s
    s3 = s2 * s
    return ((2.0 * s3 - 3.0 * s2 + 1.0) * y[i] + (s3 - 2.0 * s2 + s) * h * m[i]
            + (3.0 * s2 - 2.0 * s3) * y[i + 1] + (s3 - s2) * h * m[i + 1])


class Stepper:
    """Stateful damper for co-simulation: ``force = stepper.step(x, dt)``.

    x [m] is the damper displacement at the end of the step, dt [s] > 0 the step length.  The
    damper starts at rest in static equilibrium at ``x0``.  Measurement-chain terms of the
    model are not applied (they describe the bench, not the damper).

    Examples
    --------
    >>> from dampfit import models
    >>> st = models.Stepper("dashpot+linear", {"c": 1e5})
    >>> round(st.step(1e-4, 1e-3))       # 0.1 m/s through 100 kN s/m
    10000
    """

    def __init__(self, model: DamperModel | str, params: Mapping[str, float] | None = None,
                 x0: float = 0.0, t0: float = 0.0, temperature: float | None = None,
                 accuracy: float = 1.0, control: float = 0.0) -> None:
        self.model = get_model(model)
        self.spec = self.model.compile(params)
        self.spec.p[K.P_HINV] = 1.0 / internal_step(self.spec, accuracy)
        self.spec.p[K.P_DXINV] = _inv(internal_stroke(self.spec, accuracy))

        self._has_t = temperature is not None
        self._temp = float(temperature) if self._has_t else 0.0
        self._x0, self._t0 = float(x0), float(t0)
        self._u0 = float(control)
        self.state = np.zeros(K.NS)
        self.reset()

    def _reset_actuator(self) -> None:
        self.actuator_force = 0.0
        self._cmd = 0.0
        self._xa = self._x0

    def reset(self) -> None:
        """Return to rest in static equilibrium at the start displacement and time."""
        K.init_state_array(self.state, self.spec.p, self.spec.law_params, self._t0, self._x0,
                           self._temp, self._has_t, self._u0)
        self._reset_actuator()

    def step(self, x: float, dt: float, temperature: float | None = None,
             command: float | None = None, control: float | None = None) -> float:
        """Advance the damper by one communication step.

        Parameters
        ----------
        x : float
            Damper displacement at the end of the step [m] (+ extension).
        dt : float
            Step length [s], > 0.
        temperature : float, optional
            Oil temperature at the end of the step [K] (when the stepper was made with one; by
            default the last value).
        command : float, optional
            Force command at the end of the step [N] of a model with an actuator (linear over
            the step from the last one; by default the last value, 0 at first).
        control : float, optional
            The commanded control input at the end of the step (A or V, linear over the step;
            by default the last value: the one the stepper was made with at first).

        Returns
        -------
        float
            The damper force at the end of the step [N] (+ tension), the actuator's included.

        Raises
        ------
        ModelError
            If ``dt`` is not positive.
        """
        if not dt > 0.0:
            raise ModelError(f"step length must be positive, got dt = {dt!r}")
        tin = self._temp if temperature is None else float(temperature)
        u1 = self.state[K.S_UIN] if control is None else float(control)
        f = K.step_kernel(self.state, self.spec.p, self.spec.law_params, dt, x, tin, self._has_t,
                          u1)
        if not self.spec.has_actuator:
            if command is not None and command != 0.0:
                raise ModelError("a force command was given, but the model has no actuator")
            return f
        from dampfit.models.actuator import actuator_step

        c1 = self._cmd if command is None else float(command)
        sp = self.spec
        self.actuator_force = actuator_step(self.actuator_force, dt, self._cmd, c1, self._xa,
                                            float(x), sp.act_f_max, sp.act_tau, sp.act_stroke)
        self._cmd, self._xa = c1, float(x)
        return f + self.actuator_force

    @property
    def time(self) -> float:
        """Time of the current state [s].

        Returns
        -------
        float
        """
        return float(self.state[K.S_T])

    @property
    def force(self) -> float:
        """Damper force of the current state [N] (the actuator's included).

        Returns
        -------
        float
        """
        return float(self.state[K.S_F]) + (self.actuator_force if self.spec.has_actuator
                                           else 0.0)

    def states(self) -> dict[str, float]:
        """Internal states of the current step.

        Returns
        -------
        dict of str to float
            ``piston_displacement`` [m], ``piston_velocity`` [m/s], ``fsd_opening`` and
            ``position_opening`` [0..1], ``temperature`` [K], ``reservoir`` (FSD fraction emptied)
            and ``hysteretic`` (Bouc-Wen z [m]).
        """
        s = self.state
        return {"piston_displacement": s[K.S_XD], "piston_velocity": s[K.S_VD],
                "fsd_opening": s[K.S_SF], "position_opening": s[K.S_SP],
                "temperature": s[K.S_TEMP], "reservoir": s[K.S_Q], "hysteretic": s[K.S_Z]}
