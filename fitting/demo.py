"""``dampfit demo``: the main job on shipped data.

Until the bench, ingestion, fitting and diagnosis issues land, the demo runs the most complete
job that exists: the iFSD paper's characterisation cycles (seed 000, Figure 1 table) simulated on
a standard yaw damper (``maxwell``) and on a frequency-selective one (``ifsd``), with the
hysteresis loops, the peak forces and where the by-pass opened.
"""
from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

import models
from models._io import OutputExistsError, atomic_write

# seed 000, Figure 1: (group, amplitude [mm], peak velocity [mm/s])
IFSD_PAPER_CYCLES = [
    ("short stroke", 2.5, 10), ("short stroke", 2.5, 30), ("short stroke", 2.5, 100),
    ("large stroke", 25.0, 10), ("large stroke", 25.0, 30), ("large stroke", 25.0, 100),
    ("constant speed", 9.55, 30), ("constant speed", 4.78, 30), ("constant speed", 2.39, 30),
    ("constant speed", 1.59, 30),
]

DEMO_PARAMS = {"k_s": 9e6, "c1_rebound": 260e3, "v_knee_rebound": 0.035, "c2_rebound": 22e3,
               "c1_compression": 240e3, "v_knee_compression": 0.033, "c2_compression": 19e3}
FSD_PARAMS = {"t_open": 0.4, "force_ratio": 0.35}


def run_demo(out: Path, force: bool = False, rate: float = 1000.0, cycles: int = 3) -> int:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t_start = time.perf_counter()
    out.mkdir(parents=True, exist_ok=True)
    targets = [out / "loops.png", out / "summary.json"]
    for p in targets:
        if p.exists() and not force:
            raise OutputExistsError(f"{p}: exists already; use --force to overwrite it")
    print("dampfit demo (preview): planning, ingestion, fitting and diagnosis are not built yet;")
    print("this runs the iFSD paper's characterisation cycles (seed 000) on a standard yaw damper")
    print("model and on a frequency-selective (FSD) one, as the paper's Figure 2 does.\n")
    rows = []
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.6))
    groups = ["short stroke", "large stroke", "constant speed"]
    for group, amp_mm, v_mms in IFSD_PAPER_CYCLES:
        amp = amp_mm * 1e-3
        f = v_mms * 1e-3 / (2 * np.pi * amp)
        n = int(round(cycles * rate / f))
        t = np.arange(n + 1) / rate
        x = amp * np.sin(2 * np.pi * f * t)
        std = models.simulate("maxwell", DEMO_PARAMS, t, x)
        res = models.simulate("ifsd", {**DEMO_PARAMS, **FSD_PARAMS}, t, x, states=True)
        last = t >= t[-1] - 1.0 / f - 1e-12
        e_std = np.trapezoid(std[last], x[last])
        e_fsd = np.trapezoid(res.force[last], x[last])
        opened = bool(res.fsd_opening[last].max() > 0.5)
        rows.append({
            "group": group, "amplitude_mm": amp_mm, "velocity_mms": v_mms,
            "frequency_hz": round(f, 4), "half_period_s": round(0.5 / f, 3),
            "peak_force_standard_n": float(std[last].max()),
            "peak_force_ifsd_n": float(res.force[last].max()),
            "energy_standard_j": float(e_std), "energy_ifsd_j": float(e_fsd),
            "bypass_opened": opened,
        })
        ax = axes[groups.index(group)]
        (line,) = ax.plot(x[last] * 1e3, std[last] / 1e3, lw=1.0,
                          label=f"{amp_mm:g} mm, {v_mms:g} mm/s standard")
        ax.plot(x[last] * 1e3, res.force[last] / 1e3, "--", lw=1.0, color=line.get_color(),
                label="  iFSD")
    for ax, g in zip(axes, groups):
        ax.set_title(g)
        ax.set_xlabel("displacement [mm] (+ = extension)")
        ax.set_ylabel("force [kN] (+ = tension)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle("Hysteresis loops: standard vs frequency-selective yaw damper (simulated)")
    fig.tight_layout()
    import io

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    plt.close(fig)
    atomic_write(targets[0], buf.getvalue(), force=True)
    summary = {"kind": "dampfit demo preview", "tool_version": _version(),
               "model_standard": "maxwell", "model_ifsd": "ifsd",
               "params": {**DEMO_PARAMS, **FSD_PARAMS}, "rows": rows,
               "elapsed_s": time.perf_counter() - t_start}
    atomic_write(targets[1], json.dumps(summary, indent=2) + "\n", force=True)

    print(f"{'cycle':<15} {'A [mm]':>7} {'v [mm/s]':>8} {'f [Hz]':>7} {'T/2 [s]':>7} "
          f"{'F std [kN]':>10} {'F iFSD [kN]':>11} {'by-pass':>8}")
    for r in rows:
        print(f"{r['group']:<15} {r['amplitude_mm']:7.2f} {r['velocity_mms']:8.0f} "
              f"{r['frequency_hz']:7.3f} {r['half_period_s']:7.2f} "
              f"{r['peak_force_standard_n'] / 1e3:10.2f} {r['peak_force_ifsd_n'] / 1e3:11.2f} "
              f"{'open' if r['bypass_opened'] else 'closed':>8}")
    print(f"\nThe by-pass opens when a stroke keeps its direction longer than t_open = "
          f"{FSD_PARAMS['t_open']} s: large slow strokes and the 0.5-1 Hz constant-speed cycles.")
    print(f"wrote {targets[0]} and {targets[1]} in {summary['elapsed_s']:.1f} s")
    return 0


def _version() -> str:
    from .cli import tool_version

    return tool_version()
