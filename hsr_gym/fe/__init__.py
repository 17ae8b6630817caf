"""Full-fidelity finite-element vehicle–track–bridge solver (dissertation ch. 5; docs/fe_solver.md).

Modules: :mod:`.beam` (3-D Euler–Bernoulli element), :mod:`.assembly` (sparse
M, C, K collector, Rayleigh damping), :mod:`.bridge` (girder on bearings),
:mod:`.track_fe` (rails, pads, sleepers, ballast, subgrade; uses the bridge's
girder), :mod:`.newmark` (integrator, banded solver), :mod:`.contact` (wheel–rail
contact kernels), :mod:`.creep_contact` (the fast model's creep law in the FE), :mod:`.coupled` (vehicle on the FE track/bridge with Hertz
contact), :mod:`._fast` (the compiled time loop), :mod:`.validation` (closed-form
cases), :mod:`.benchmark`.
"""
from .coupled import CoupledFE, FEResult
from .track_fe import FESettings, build_track_model, load_fe_settings

__all__ = ["CoupledFE", "FEResult", "FESettings", "build_track_model", "load_fe_settings"]
