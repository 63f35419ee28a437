r"""The vehicle linearised on a card's measured complex-stiffness grid: at the hunting
frequency and each amplitude of the grid the damper is the Maxwell element with that K*,

.. math:: \frac{1}{K^*} = \frac{1}{k} + \frac{1}{i\omega c}, \qquad
          k = \frac{1}{\mathrm{Re}(1/K^*)}, \quad c = \frac{-1}{\omega\,\mathrm{Im}(1/K^*)},

and the linear critical speed is found; the same from the model's simulated K* at that stroke.
The hunting frequency starts at the card's own linear one and is updated once from each
amplitude's result (``dampfit vehicle --kstar-grid``)."""
from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np


def maxwell_of(kstar: complex, omega: float) -> tuple[float, float] | None:
    """The Maxwell element (a spring k [N/m] in series with a dashpot c [N s/m]) that has the
    complex stiffness K* at omega; None when K* is no such element (a negative storage or
    loss).

    Parameters
    ----------
    kstar : complex
        K' + i K'' [N/m].
    omega : float
        [rad/s].

    Examples
    --------
    >>> import numpy as np
    >>> k, c, w = 9.5e6, 2.4e5, 2 * np.pi * 4.3
    >>> got = maxwell_of(k * 1j * w * c / (k + 1j * w * c), w)
    >>> round(got[0] / 1e6, 6), round(got[1] / 1e3, 6)
    (9.5, 240.0)
    """
    if kstar == 0:
        return None
    inv = 1.0 / kstar
    if not (inv.real > 0 and inv.imag < 0):
        return None
    return 1.0 / inv.real, -1.0 / (omega * inv.imag)


@dataclass
class Linearised:
    """The damper at one amplitude taken as a Maxwell element.

    Attributes
    ----------
    hunting_frequency_hz : float
        The frequency it was linearised at [Hz].
    k_s_eq_n_per_m, c_eq_ns_per_m : float or None
        The element's spring [N/m] and dashpot [N s/m].
    critical_speed_ms : float or None
        The vehicle's linear critical speed with it [m/s] (None: stable over the sweep).
    frequency_outside_grid : bool
        The frequency lies outside the grid's (K* held at its nearest end).
    error : str or None
        Why there is no element (a K* that is no spring-and-dashpot).
    """

    hunting_frequency_hz: float
    k_s_eq_n_per_m: float | None = None
    c_eq_ns_per_m: float | None = None
    critical_speed_ms: float | None = None
    frequency_outside_grid: bool = False
    error: str | None = None

    def to_dict(self) -> dict:
        """The JSON (an ``error`` entry only when there is one)."""
        d = asdict(self)
        if d["error"] is None:
            del d["error"]
        return d

    def report(self) -> str:
        """One phrase: the critical speed and the element."""
        if self.error:
            return self.error
        vc = self.critical_speed_ms
        return (f"v_c {'-' if vc is None else f'{vc:.1f}'} m/s (k {self.k_s_eq_n_per_m / 1e6:.3g}"
                f" MN/m, c {self.c_eq_ns_per_m / 1e3:.3g} kN s/m at "
                f"{self.hunting_frequency_hz:.2f} Hz)")


@dataclass
class GridSpeed:
    """One amplitude of the grid: the damper linearised from its measured K* and from the
    model's at the same stroke.

    Attributes
    ----------
    amplitude_mm : float
        The grid's amplitude [mm] (its tests' mean).
    measured, model : Linearised
    """

    amplitude_mm: float
    measured: Linearised
    model: Linearised

    def to_dict(self) -> dict:
        """The JSON: ``amplitude_mm``, ``measured``, ``model``."""
        return {"amplitude_mm": self.amplitude_mm, "measured": self.measured.to_dict(),
                "model": self.model.to_dict()}

    @classmethod
    def from_dict(cls, d: dict) -> GridSpeed:
        """The amplitude's result back from its JSON (:meth:`to_dict`).

        Parameters
        ----------
        d : dict
            ``amplitude_mm``, ``measured``, ``model``.
        """
        return cls(d["amplitude_mm"], Linearised(**d["measured"]), Linearised(**d["model"]))

    def report(self) -> str:
        """One line: both critical speeds at this amplitude."""
        return (f"at {self.amplitude_mm:.3g} mm: measured {self.measured.report()}; "
                f"model {self.model.report()}")


def grid_speeds(veh, model, values: dict, grid: list[dict], speeds, f_start: float | None,
                name: str = "card") -> list[GridSpeed]:
    """The linear critical speed against the damper's amplitude (module docstring).

    Parameters
    ----------
    veh : Vehicle
        The vehicle.
    model : DamperModel
        The card's model (for the model's K*).
    values : dict
        Its parameter values (SI).
    grid : list of dict
        The card's ``kstar_grid``.
    speeds : ndarray
        The speed sweep [m/s].
    f_start : float or None
        The card's own hunting frequency [Hz] (None: the grid's median frequency).
    name : str
        The damper's name in the vehicle.

    Returns
    -------
    list of GridSpeed
    """
    from dampfit.models.frequency import simulated_kstar
    from dampfit.models.kstargrid import amplitude_groups
    from dampfit.vehicle.hunting import stability
    from dampfit.vehicle.model import YawDamper

    out = []
    for a, rows in amplitude_groups(grid):
        fs = np.array([r["frequency_hz"] for r in rows])

        def kstar(f, which, rows=rows, fs=fs, a=a):
            if which == "measured":
                return complex(np.interp(f, fs, [r["storage_n_per_m"] for r in rows]),
                               np.interp(f, fs, [r["loss_n_per_m"] for r in rows]))
            h = simulated_kstar(model, values, [f], a * 1e-3)[0]
            return complex(h.k_storage, h.k_loss)

        got = {}
        for which in ("measured", "model"):
            f_h = f_start or float(np.median(fs))
            res = None
            for _ in range(2):
                ks = kstar(f_h, which)
                mx = maxwell_of(ks, 2 * np.pi * f_h)
                if mx is None:
                    res = Linearised(f_h, error=f"K* = {ks.real / 1e6:.4g} + "
                                                f"{ks.imag / 1e6:.4g}i MN/m at {f_h:.3g} Hz is "
                                                "no spring-and-dashpot")
                    break
                st = stability(veh, YawDamper(f"{name} at {a:g} mm ({which})", k_s=mx[0],
                                              c0=mx[1]), speeds)
                res = Linearised(f_h, mx[0], mx[1], st.critical_speed,
                                 bool(f_h < fs[0] or f_h > fs[-1]))
                if not st.frequency:
                    break
                f_h = st.frequency
            got[which] = res
        out.append(GridSpeed(a, got["measured"], got["model"]))
    return out
