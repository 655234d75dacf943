"""The numpydoc wording the controllers' functions share, written once.

``bstdndo_controller``, ``smc_controller`` and ``cascade_controller`` (and their
validators) take the same settings; a docstring line ``{{key}}`` stands for the entry
``key`` of :data:`SHARED_DOCS`, put in by :data:`shared_docs` at that line's indent
(:mod:`smehs_sym.docstrings`), so ``help()`` and the numpydoc test read the full text.
The law-building helpers share their parameter entries (``ctx``, ``inputs``,
``spools``, ``disc``, ...) the same way; an entry may itself hold marker lines.
"""

from __future__ import annotations

from smehs_sym.docstrings import fill_from

SHARED_DOCS: dict[str, str] = {
    "nominal": """\
nominal : RigParameters
    The controller's model of the rig (becomes the tail of ``pc``).""",
    "sample_time": """\
sample_time : float
    Ts, s (ω_v·Ts ≤ 1.4 for both valves).""",
    "ads_gain": """\
ads_gain : float
    K_a, Pa·s²/m (0 disables ADS).""",
    "meter_out_gains, front_end": """\
meter_out_gains, front_end : MeterOutGains, FrontEndGains
    Meter-out regulator gains, measurement-side settings (observer speeds).""",
    "discretisation": """\
td_scaling, ndo_method, td_substeps, spool_model_substeps, velocity_estimator
    Discretisation choices, as for ``bstdndo_controller``.""",
    "directions": """\
directions : {"extend", "both"}
    The paper's extending roles, or roles that follow the demanded motion (valve 2
    meters in and controls the position while retracting, valve 1 holds p1 at the
    third reference ``p1_set``).""",
    "spool_model": """\
spool_model : {"rk4", "exact"}
    The controller's spool models: RK4 substeps (default) or one exact discrete
    step of their linear part (see :class:`~smehs_sym.controllers.frontend.Discretisation`).""",
    "returns": """\
Returns
-------
DiscreteController
    ``step(xc, y, r, pc) -> (u, xc_next, diag)`` with y = (x_L, p1, p2),
    r = (x_d, p2_set).

Raises
------
ValueError
    Naming the field, value and unit, for settings unstable or ill-posed at Ts.""",
    "ctx": """\
ctx : LawContext
    The control law's context (y, r, pc and its states).""",
    "inputs": """\
inputs : Inputs
    This sample's checked measurements and references (:func:`read_inputs`).""",
    "spools": """\
spools : SpoolModels
    The controller's spool models at this sample (:func:`spool_models`).""",
    "p_nominal": """\
p_nominal : ca.SX
    The controller's nominal plant parameter vector (no load).""",
    "disc": """\
disc : Discretisation
    Gives Ts, s, and the structural choices used here.""",
    "fe": """\
fe : dict[str, ca.SX]
    Front-end parameter symbols by :class:`FrontEndGains` field name.""",
    "spool, spool_rate": """\
spool, spool_rate : ca.SX
    x_v (units of rated travel) and ẋ_v (1/s) at the start of the sample.""",
    "valve (eqs)": """\
valve : {1, 2}
    Meter-in (eq. 17) or meter-out (eq. 18) valve.""",
    "P, p_nominal (by name)": """\
P : SymbolicParameters
    The controller's rig parameters, by name.
p_nominal : ca.SX
    The same parameters as the ``pc`` vector the nominal model takes.""",
    "valve": """\
valve : {1, 2}
    Meter-in or meter-out valve.""",
    "P": """\
P : SymbolicParameters
    The controller's rig model.""",
    "valve error": """\
ValueError
    If ``valve`` is neither 1 nor 2.""",
    "x_hat, p_nominal": """\
x_hat : ca.SX
    The controller's state estimate x̂ (8-vector, plant state order and units).
p_nominal : ca.SX
    The controller's nominal plant parameter vector (``plant().ode`` parameters).""",
    "ctx, inputs, spools, p_nominal": """\
{{ctx}}
{{inputs}}
{{spools}}
{{p_nominal}}""",
    "td state": """\
position : casadi.SX
    x1, in the unit of the signal (m or Pa).
rate : casadi.SX
    x2, the signal's unit per second.
signal : casadi.SX
    The input v, in its own unit.
speed : casadi.SX
    The TD speed r, 1/s.
exponent : casadi.SX
    The power α of :func:`fal`, dimensionless.
linear_zone : casadi.SX
    The half-width δ of fal's linear zone, in the unit of the signal.""",
    "td signal": """\
{{ctx}}
name : str
    Suffix of the TD's two state names.
unit : str
    SI unit of ``signal``.
signal : ca.SX
    The signal to track, in ``unit``.
speed : ca.SX
    TD speed r, 1/s.
exponent : ca.SX
    Exponent α of the TD's fal, 1.
linear_zone : ca.SX
    Linear zone δ of the fal, in ``unit``.
{{disc}}""",
    "td grid": """\
sample_time : float
    The sample time Ts, s.
substeps : int
    The number N of substeps per sample.
scaling : str
    ``"r2"`` or ``"r"``, see :func:`td_stiffness`.""",
    "Parameters: name, value, unit": """\
Parameters
----------
name : str
    The field name, for the message.
value : float
    Its value, in ``unit``.
unit : str
    Its unit, for the message.""",
    "Parameters: gains -> raises": """\
Parameters
----------
gains : object
    A gains dataclass declared with :func:`gain_field`.

Raises
------
ValueError""",
    "Parameters: name, value, unit -> raises": """\
{{Parameters: name, value, unit}}

Raises
------
ValueError""",
    "validator": """\
front_end : FrontEndGains
    The measurement-side settings (NDO gains, 1/s; TD speeds, 1/s).
nominal : RigParameters
    The controller's model of the rig.
disc : Discretisation
    Ts, s, and the structural choices.

Raises
------
ValueError
    Naming the field, its value and unit, for the first setting that fails.""",
}
"""Docstring pieces by key: parameter entries and whole sections, unindented."""

shared_docs = fill_from(SHARED_DOCS)
"""The decorator that fills ``{{key}}`` lines from :data:`SHARED_DOCS`
(:func:`smehs_sym.docstrings.fill_from`)."""
