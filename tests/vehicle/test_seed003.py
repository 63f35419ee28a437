"""Seed 003 (Dusza 2022, Table 2, straight track) against coach-003: critical speeds 61.7 m/s
without anti-yaw dampers, 107.9 with the degressive ones (200 kN s/m up to 0.1 m/s, then
20 kN s/m) and 118.4 with the linear 200 kN s/m ones, all behind 30 MN/m; the benefit of the
linear damper 118.4 / 61.7 = 1.92.

What the preset assumes where the paper gives no figure is in its ``[assumptions]``; the one
that moves these figures most is the creep: Kalker's full linear coefficients (creep factor
1, the preset) against a reduced creep (0.6, the factor often taken for real rail surfaces).
The seed's model uses FASTSIM, whose linear limit is close to Kalker's coefficients, so
the preset keeps 1.  With it the linear damper falls 26 % short; with 0.6
every figure is within the issue's 20 % and the benefit within 15 %.  Both are asserted, so
that a change of either shows.  Also checked and not the cause: the seed's laterally
flexible track (table A3: rails on sleepers on ballast under each wheelset) moves the two
critical speeds by +2.3 % and -1.6 % (docs/checks/flexible_track.py, a 22-DOF model written
for the purpose).
"""
from dataclasses import replace

import numpy as np
import pytest

from dampfit import vehicle as V

SEED = {"none": 61.7, "degressive": 107.9, "linear": 118.4}
SPEEDS = np.arange(20.0, 250.0, 2.0)


def _dampers():
    lin = {"k_s": 30e6, "c1_rebound": 200e3, "v_knee_rebound": 0.1, "c2_rebound": 200e3,
           "c1_compression": 200e3, "v_knee_compression": 0.1, "c2_compression": 200e3}
    deg = {**lin, "c2_rebound": 20e3, "c2_compression": 20e3}
    return {"none": None, "degressive": V.yaw_damper("maxwell", deg, "degressive"),
            "linear": V.yaw_damper("maxwell", lin, "linear")}


def _speeds(veh):
    return {k: V.stability(veh, d, SPEEDS).critical_speed for k, d in _dampers().items()}


def test_seed_003_with_the_preset():
    """The preset (creep factor 1): none 61.5 (-0.3 %), degressive 87.9 (-18.5 %), linear 87.9
    (-25.8 %), benefit 1.43 (-25.6 %).  In the seed's order none < degressive <= linear (the
    two dampers are one law below the 0.1 m/s knee, which hunting at small amplitude does
    not reach: the paper says their diagrams cover each other there)."""
    v = _speeds(V.load_vehicle("coach-003"))
    assert v["none"] == pytest.approx(SEED["none"], rel=0.01)
    assert v["degressive"] == pytest.approx(SEED["degressive"], rel=0.20)
    assert v["none"] < v["degressive"] <= v["linear"]
    # the shortfall with the linear damper, as documented (docs/vehicle.md): not within 20 %
    assert 0.70 < v["linear"] / SEED["linear"] < 0.80
    assert 0.70 < (v["linear"] / v["none"]) / (SEED["linear"] / SEED["none"]) < 0.80


def test_seed_003_with_a_reduced_creep():
    """Creep factor 0.6: none 59.8 (-3 %), degressive = linear 101.8 (-5.7 % and -14 %),
    benefit 1.70 (-11 %): each within 20 % and the benefit within 15 %, in the seed's order
    (degressive <= linear, as above)."""
    v = _speeds(replace(V.load_vehicle("coach-003"), creep_factor=0.6))
    for k, ref in SEED.items():
        assert v[k] == pytest.approx(ref, rel=0.20), (k, v[k])
    assert v["none"] < v["degressive"] <= v["linear"]
    benefit = v["linear"] / v["none"]
    assert benefit == pytest.approx(SEED["linear"] / SEED["none"], rel=0.15)
