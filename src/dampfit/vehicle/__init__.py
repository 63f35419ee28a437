"""The railway vehicle that consumes damper cards: linear hunting stability of a bogie
vehicle (:mod:`~dampfit.vehicle.stability`), wheel/rail contact geometry from profiles
(:mod:`~dampfit.vehicle.wheelrail`), the damper force through a curve transition, the presets
(``presets/*.toml``) and the HTML report (:mod:`~dampfit.vehicle.report`).  Sits above
:mod:`dampfit.fitting`; uses the damper models and cards of :mod:`dampfit.models`."""
