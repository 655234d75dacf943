"""smehs-sym: symbolic modelling, analysis, simulation and C export for SMEHS.

Separating-metering electro-hydraulic systems: one servo valve meters oil into a
cylinder to control position, a second meters it out to hold the back-pressure.

Each subpackage is one layer and imports only the layers before it: ``plant``
(parameters, the symbolic model, operating points), ``linear`` (linearisation, modes,
damping maps, frequency responses, loci), ``controllers``, ``loop`` (the plant step,
closed-loop simulation, the sampled-loop analyses, tuning), then ``paper``,
``identification`` (rig parameters fitted to logs), ``codegen``,
``energy`` (energy accounts, supply models, the Pareto study over K_a) and
``presentation``, then ``benchmarks`` and ``cli`` (the ``smehs-sym`` command).
``smehs_sym.atomic`` writes files and folders for all of them.

The names a user starts from are importable from here (``docs/tutorial.py`` walks
through them)::

    RigParameters, PAPER_RIG              rig parameters (SI), the paper's rig
    allow_unusual                         accept values outside the plausible ranges
    solve_operating_point, OperatingPoint steady operating points
    plant_functions                       the symbolic plant's CasADi Functions
                                          (``smehs_sym.plant.model.plant``; the name
                                          ``plant`` here is the subpackage)
    linearize_plant, LinearModel          exact linearisation (more models in
                                          ``smehs_sym.linear.linearize``)
    analyze_damping                       python-control ``damp`` + the hydraulic mode
    bstdndo_controller, smc_controller, cascade_controller
    simulate, SimulationResult            sampled-data closed-loop simulation
    tracking_scenario, damping_scenario   the paper's two experiments (§5.2, §5.3)
    generate_c                            C code of a controller for a firmware target

They are loaded on first use, so ``import smehs_sym`` stays light.
"""

from __future__ import annotations

import importlib
from typing import Any

from smehs_sym.plant.model import INPUTS, OUTPUTS, STATES
from smehs_sym.plant.operating_point import (
    OperatingPoint,
    OperatingPointError,
    solve_operating_point,
)
from smehs_sym.plant.params import PAPER_RIG, RigParameters, allow_unusual

_LAZY: dict[str, str] = {
    "plant_functions": "smehs_sym.plant.model:plant",
    "LinearModel": "smehs_sym.linear.linearize:LinearModel",
    "linearize_plant": "smehs_sym.linear.linearize:linearize_plant",
    "analyze_damping": "smehs_sym.linear.modes:analyze_damping",
    "DampingAnalysis": "smehs_sym.linear.modes:DampingAnalysis",
    "bstdndo_controller": "smehs_sym.controllers.bstdndo:bstdndo_controller",
    "smc_controller": "smehs_sym.controllers.smc:smc_controller",
    "cascade_controller": "smehs_sym.controllers.cascade:cascade_controller",
    "DiscreteController": "smehs_sym.controllers.base:DiscreteController",
    "simulate": "smehs_sym.loop.simulate:simulate",
    "SimulationResult": "smehs_sym.loop.simulate:SimulationResult",
    "SimulationError": "smehs_sym.loop.simulate:SimulationError",
    "Scenario": "smehs_sym.loop.scenarios:Scenario",
    "tracking_scenario": "smehs_sym.paper.scenarios:tracking_scenario",
    "damping_scenario": "smehs_sym.paper.scenarios:damping_scenario",
    "generate_c": "smehs_sym.codegen.generate:generate_c",
}
"""Public name -> ``module:attribute``, imported on first access (PEP 562)."""

__all__ = [
    "INPUTS", "OUTPUTS", "PAPER_RIG", "STATES", "OperatingPoint", "OperatingPointError",
    "RigParameters", "allow_unusual", "solve_operating_point", *_LAZY,
]
__version__ = "0.1.0"


def __getattr__(name: str) -> Any:
    """Import a name of :data:`_LAZY` on first access.

    Parameters
    ----------
    name : str
        The attribute asked for.

    Returns
    -------
    object
        The function or class it names.

    Raises
    ------
    AttributeError
        For a name that is neither a submodule nor one of :data:`_LAZY`.
    """
    if name in _LAZY:
        module, attribute = _LAZY[name].split(":")
        value = getattr(importlib.import_module(module), attribute)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'smehs_sym' has no attribute {name!r}")


def __dir__() -> list[str]:
    """The module's names, the lazily imported ones included.

    Returns
    -------
    list of str
        Sorted attribute names.
    """
    return sorted(set(globals()) | set(_LAZY))
