"""The symbolic building blocks of the SMEHS plant (:mod:`smehs_sym.plant.model`), in
CasADi, used by the plant and by the controllers: the parameter symbols, the smooth
functions, the orifice and pressure-limit flows, cavitation softening, chamber volumes,
friction, end stops and the servo valves' spool dynamics.
"""

from __future__ import annotations

import casadi as ca

from smehs_sym.docstrings import fill_from
from smehs_sym.plant.signals import PARAMETER_NAMES


class SymbolicParameters:
    """Attribute access to the entries of a symbolic parameter vector ``p``.

    ``P = SymbolicParameters(p); P.bulk_modulus`` is ``p[k]`` for the right ``k``.
    Derived quantities (areas, valve coefficients) are properties, so every module
    that needs them derives them here and nowhere else.
    """

    def __init__(self, p: ca.SX | ca.MX) -> None:
        if p.numel() != len(PARAMETER_NAMES):
            raise ValueError(
                f"parameter vector has {p.numel()} entries, expected {len(PARAMETER_NAMES)}"
            )
        self._p = p

    def __getattr__(self, name: str) -> ca.SX:
        try:
            k = PARAMETER_NAMES.index(name)
        except ValueError:
            raise AttributeError(name) from None
        return self._p[k]

    @property
    def piston_area(self) -> ca.SX:
        """A1 = π/4·D², m²."""
        return ca.pi / 4 * self.piston_diameter**2

    @property
    def annulus_area(self) -> ca.SX:
        """A2 = π/4·(D² − d²), m²."""
        return ca.pi / 4 * (self.piston_diameter**2 - self.rod_diameter**2)

    @property
    def meter_in_valve_coefficient(self) -> ca.SX:
        """K_v1 = Q_rated,1 / √Δp_land, m³/(s·√Pa) per unit spool opening."""
        return self.meter_in_rated_flow / ca.sqrt(self.rated_land_pressure_drop)

    @property
    def meter_out_valve_coefficient(self) -> ca.SX:
        """K_v2 = Q_rated,2 / √Δp_land, m³/(s·√Pa) per unit spool opening."""
        return self.meter_out_rated_flow / ca.sqrt(self.rated_land_pressure_drop)


# --- Building blocks (symbolic, used by the plant and by the controllers) -------------


SMOOTH_FORMS: tuple[str, ...] = ("exact", "polynomial")
"""How the plant's smooth limits are written: ``"exact"`` (softplus and tanh through exp,
log1p, tanh: the model) or ``"polynomial"`` (:func:`softplus_polynomial`,
:func:`tanh_polynomial`: the same onsets with no transcendental function, a fast form for
the compiled fixed-step loop, checked against the exact model and CVODES in the tests)."""

SOFTPLUS_POLYNOMIAL = (6.12887543, 0.11244355, 0.09793066)
"""(a, α, γ) of :func:`softplus_polynomial`: fitted for the smallest largest deviation
from log(1 + e^z), 5.9e-3 (the exact value at 0 is log 2 = 0.693)."""

TANH_POLYNOMIAL = (3.38108113, 5.9628527)
"""(b, δ) of :func:`tanh_polynomial`: fitted for the smallest largest deviation from
tanh, 3.1e-3."""


_DOCS = {
    "Parameters: z": """\
Parameters
----------
z : ca.SX
    Argument, dimensionless.""",
    "spool, pressure": """\
spool : ca.SX
    Spool position x_v, units of rated travel (clipped to [−1, 1] here).
pressure : ca.SX
    Chamber pressure p, Pa gauge.""",
}
"""Docstring pieces the blocks share (:func:`smehs_sym.docstrings.fill_from`)."""
_shared_docs = fill_from(_DOCS)


def _check_form(form: str) -> None:
    if form not in SMOOTH_FORMS:
        raise ValueError(f"form = {form!r} is not one of {SMOOTH_FORMS}")


@_shared_docs
def softplus_polynomial(z: ca.SX) -> ca.SX:
    """A transcendental-free softplus: max(z, 0) + a·(1 − r)³(α + β r + γ r²), r = min(|z|/a, 1).

    β = 3α − 1/2 gives the slope 1/2 at z = 0; the correction and its first two
    derivatives vanish at |z| = a, so the function is C² and equals max(z, 0) exactly for
    |z| ≥ a = 6.1 (where log(1 + e^z) differs from it by less than 2.2e-3). Largest
    deviation from log(1 + e^z): 5.9e-3 (:data:`SOFTPLUS_POLYNOMIAL`).

    {{Parameters: z}}

    Returns
    -------
    ca.SX
        The smooth ramp, dimensionless, non-negative.
    """
    a, alpha, gamma = SOFTPLUS_POLYNOMIAL
    r = ca.fmin(ca.fabs(z) / a, 1)
    q = 1 - r
    return ca.fmax(z, 0) + a * q * q * q * (alpha + r * ((3 * alpha - 0.5) + gamma * r))


def _tanh_polynomial_coefficients() -> tuple[float, ...]:
    """S(r) = (1 − (1 − r)³(1 + c₁r + c₂r² + δr³)) / r in powers of r (r⁰ … r⁵)."""
    b, delta = TANH_POLYNOMIAL
    c1, c2 = 3 - b, 6 - 3 * b
    return (3 - c1, 3 * c1 - c2 - 3, 1 + 3 * c2 - 3 * c1 - delta, 3 * delta - 3 * c2 + c1,
            c2 - 3 * delta, delta)


@_shared_docs
def tanh_polynomial(z: ca.SX) -> ca.SX:
    """A transcendental-free tanh: sign(z)·(1 − (1 − r)³(1 + c₁r + c₂r² + δr³)), r =
    min(|z|/b, 1), written as t·S(|t|) with t = z/b clipped to [−1, 1] so that its
    derivative at z = 0 is 1 (not the 0 of sign's).

    c₁ = 3 − b gives the slope 1 at 0 and c₂ = 6 − 3b a zero curvature there (the
    function is odd and C²); it is ±1 exactly for |z| ≥ b = 3.4 (where tanh differs
    from ±1 by less than 2.3e-3). Largest deviation from tanh: 3.1e-3
    (:data:`TANH_POLYNOMIAL`).

    {{Parameters: z}}

    Returns
    -------
    ca.SX
        The smooth sign, in [−1, 1].
    """
    b = TANH_POLYNOMIAL[0]
    t = ca.fmin(ca.fmax(z / b, -1), 1)
    r = ca.fabs(t)
    *low, high = _tanh_polynomial_coefficients()
    horner = high
    for c in reversed(low):
        horner = horner * r + c
    return ca.fmin(ca.fmax(t * horner, -1), 1)  # S(1) = 1 up to rounding: exactly ±1


EXP_CUTOFF = 700.0
"""Beyond this argument e^(−a) is taken as exactly 0 (:func:`exp_of_negative`):
e^(−700) ≈ 1e-304, below the rounding of any term it is added to; from 745.2 libm's
exp returns 0 anyway, through its underflow path (about 150 instructions a call)."""


def exp_of_negative(a: ca.SX) -> ca.SX:
    """e^(−a) for a ≥ 0, exactly 0 for a ≥ :data:`EXP_CUTOFF`, so the generated C never
    takes libm's underflow path (the spools' travel stops sit at a ≈ 4 500 in normal
    travel, several times per RHS evaluation).

    Parameters
    ----------
    a : ca.SX
        The argument, dimensionless, ≥ 0.

    Returns
    -------
    ca.SX
        e^(−a), or 0 beyond the cut-off (NaN for a NaN).
    """
    # NaN compares false both ways: it stays NaN (a simulator's divergence check needs it)
    return ca.if_else(a < EXP_CUTOFF, ca.exp(-ca.fmin(a, EXP_CUTOFF)),
                      ca.if_else(a >= EXP_CUTOFF, 0, float("nan")))


@_shared_docs
def softplus(z: ca.SX, form: str = "exact") -> ca.SX:
    """log(1 + e^z), evaluated without overflow (or its polynomial form).

    {{Parameters: z}}
    form : {"exact", "polynomial"}
        :data:`SMOOTH_FORMS`: ``"polynomial"`` is :func:`softplus_polynomial`.

    Returns
    -------
    ca.SX
        max(z, 0) + log1p(exp(−|z|)), dimensionless, positive.
    """
    _check_form(form)
    if form == "polynomial":
        return softplus_polynomial(z)
    return ca.fmax(z, 0) + ca.log1p(exp_of_negative(ca.fabs(z)))


@_shared_docs
def smooth_sign(z: ca.SX, form: str = "exact") -> ca.SX:
    """tanh(z) (or its polynomial form, :func:`tanh_polynomial`).

    {{Parameters: z}}
    form : {"exact", "polynomial"}
        :data:`SMOOTH_FORMS`.

    Returns
    -------
    ca.SX
        The smooth sign of z, in (−1, 1).
    """
    _check_form(form)
    return tanh_polynomial(z) if form == "polynomial" else ca.tanh(z)


def regularised_sqrt(dp: ca.SX, transition: ca.SX) -> ca.SX:
    """Signed square root sign(Δp)·√|Δp|, blended to a laminar law near Δp = 0.

    Exactly the turbulent law of eqs. (1)–(3) for |Δp| ≥ Δp_t. Inside the band a cubic
    √Δp_t·(5/4·r − 1/4·r³), r = Δp/Δp_t, joins it with matching value and slope, so
    the function is odd, C¹, and has the finite slope 5/(4√Δp_t) at Δp = 0.

    Parameters
    ----------
    dp : ca.SX
        Pressure difference across the orifice Δp, Pa.
    transition : ca.SX
        Half-width Δp_t of the laminar band, Pa (positive).

    Returns
    -------
    ca.SX
        The regularised root φ(Δp), √Pa.
    """
    r = dp / transition
    laminar = ca.sqrt(transition) * (1.25 * r - 0.25 * r**3)
    turbulent = ca.sign(dp) * ca.sqrt(ca.fmax(ca.fabs(dp), transition))
    return ca.if_else(ca.fabs(dp) >= transition, turbulent, laminar)


def _orifice_terms(
    spool: ca.SX, pressure: ca.SX, P: SymbolicParameters
) -> tuple[ca.SX, ca.SX, ca.SX, ca.SX, ca.SX, ca.SX]:
    """The pieces of eqs. (1)–(3) for one valve port: ``(x⁺, x⁻, φ(Δp_s), φ(Δp_t),
    Δp_s, Δp_t)`` with Δp_s = p_s − p (supply land), Δp_t = p − p_0 (tank land).

    The opening is clipped to the rated travel [−1, 1] and split into the two lands with
    x⁺ = (x + |x|)/2, x⁻ = (x − |x|)/2.
    """
    opening = ca.fmin(ca.fmax(spool, -1), 1)
    to_supply = (opening + ca.fabs(opening)) / 2
    to_tank = (opening - ca.fabs(opening)) / 2
    dpt = P.orifice_transition_pressure
    dp_supply = P.supply_pressure - pressure
    dp_tank = pressure - P.tank_pressure
    return (to_supply, to_tank, regularised_sqrt(dp_supply, dpt),
            regularised_sqrt(dp_tank, dpt), dp_supply, dp_tank)


@_shared_docs
def orifice_flow(
    spool: ca.SX, pressure: ca.SX, coefficient: ca.SX, P: SymbolicParameters
) -> ca.SX:
    """Flow into a chamber through one servo valve, eqs. (1)–(3), m³/s.

    A positive spool connects the chamber to supply (Δp = p_s − p), a negative spool to
    tank (Δp = p − p_0). The opening is clipped to the rated travel [−1, 1]. The split
    into the two lands uses x⁺ = (x + |x|)/2, x⁻ = (x − |x|)/2, so that at x_v = 0
    the derivative is the mean of the two lands' flow gains (a critically lapped valve
    has a kink there). Null leakage K_c0 is added as a laminar term.

    Parameters
    ----------
    {{spool, pressure}}
    coefficient : ca.SX
        Valve flow coefficient K_v, m³/(s·√Pa) per unit opening
        (:attr:`SymbolicParameters.meter_in_valve_coefficient` or the meter-out one).
    P : SymbolicParameters
        Rig parameters (supply and tank pressure, transition pressure, null leakage).

    Returns
    -------
    ca.SX
        Flow into the chamber, m³/s (negative when the chamber drains).
    """
    to_supply, to_tank, root_supply, root_tank, dp_supply, dp_tank = _orifice_terms(
        spool, pressure, P)
    turbulent = coefficient * (to_supply * root_supply + to_tank * root_tank)
    null_leakage = P.valve_null_pressure_coefficient * (dp_supply - dp_tank) / 2
    return turbulent + null_leakage


@_shared_docs
def orifice_paths(
    spool: ca.SX, pressure: ca.SX, coefficient: ca.SX, P: SymbolicParameters
) -> tuple[ca.SX, ca.SX, ca.SX, ca.SX]:
    """The four flow paths of one valve port, each positive in its own direction, m³/s.

    ``(supply land, tank land, null supply, null tank)``: the metering lands
    K_v·x⁺·φ(p_s − p) from supply into the chamber and −K_v·x⁻·φ(p − p_0) from the
    chamber to tank, and the null leakage of :func:`orifice_flow` read as two laminar
    paths, K_c0/2·(p_s − p) from supply and K_c0/2·(p − p_0) to tank. Their balance
    supply land − tank land + null supply − null tank is :func:`orifice_flow` (to
    rounding): the same terms, summed in another order.

    Parameters
    ----------
    {{spool, pressure}}
    coefficient : ca.SX
        Valve flow coefficient K_v, m³/(s·√Pa) per unit opening.
    P : SymbolicParameters
        Rig parameters.

    Returns
    -------
    tuple of ca.SX
        ``(supply land, tank land, null supply, null tank)`` flows, m³/s each.
    """
    to_supply, to_tank, root_supply, root_tank, dp_supply, dp_tank = _orifice_terms(
        spool, pressure, P)
    half_leak = P.valve_null_pressure_coefficient / 2
    return (coefficient * (to_supply * root_supply), -coefficient * (to_tank * root_tank),
            half_leak * dp_supply, half_leak * dp_tank)


def _limit_terms(pressure: ca.SX, P: SymbolicParameters) -> tuple[ca.SX, ca.SX, ca.SX]:
    """``(g·w, softplus argument below p_cav, softplus argument above p_relief)``."""
    w = P.pressure_limit_width
    g = P.pressure_limit_conductance
    return g * w, (P.cavitation_pressure - pressure) / w, (pressure - P.relief_pressure) / w


def pressure_limit_flow(pressure: ca.SX, P: SymbolicParameters, form: str = "exact"
                        ) -> ca.SX:
    """Flow into a chamber through the anti-cavitation and relief paths, m³/s.

    Smooth (softplus) conductances that feed the chamber below the cavitation pressure
    and vent it above the relief pressure; negligible between the two.

    Parameters
    ----------
    pressure : ca.SX
        Chamber pressure p, Pa gauge.
    P : SymbolicParameters
        Rig parameters (cavitation and relief pressures, limit width and conductance).
    form : {"exact", "polynomial"}
        How the softplus is written (:data:`SMOOTH_FORMS`).

    Returns
    -------
    ca.SX
        Net flow into the chamber, m³/s (positive below p_cav, negative above p_relief).
    """
    scale, below, above = _limit_terms(pressure, P)
    return scale * (softplus(below, form) - softplus(above, form))


def pressure_limit_paths(pressure: ca.SX, P: SymbolicParameters, form: str = "exact"
                         ) -> tuple[ca.SX, ca.SX]:
    """``(anti-cavitation inflow, relief outflow)`` of :func:`pressure_limit_flow`, m³/s.

    Both positive; their difference is :func:`pressure_limit_flow` (to rounding). For
    the energy account the anti-cavitation check valve draws from tank and the relief
    vents to tank, both at p_0.

    Parameters
    ----------
    pressure : ca.SX
        Chamber pressure p, Pa gauge.
    P : SymbolicParameters
        Rig parameters.
    form : {"exact", "polynomial"}
        How the softplus is written (:data:`SMOOTH_FORMS`).

    Returns
    -------
    tuple of ca.SX
        ``(anti-cavitation flow into the chamber, relief flow out of it)``, m³/s each.
    """
    scale, below, above = _limit_terms(pressure, P)
    return scale * softplus(below, form), scale * softplus(above, form)


def cavitation_softening(pressure: ca.SX, P: SymbolicParameters) -> ca.SX:
    """Factor on the bulk modulus for air release and cavitation at low pressure, 1.

    Exactly 1 at and above the air-release pressure p_ar; s_min (the cavitated ratio) at
    and below the cavitation pressure p_cav; in between s_min + (1 − s_min)·r²(3 − 2r),
    r = (p − p_cav)/(p_ar − p_cav), which is C¹. A chamber whose volume grows faster
    than it is fed therefore forms a soft void near p_cav instead of reaching a
    negative absolute pressure, and the void is compressed away (reversibly) when the
    flow turns. Always positive, so the pressure can always rise again.

    Parameters
    ----------
    pressure : ca.SX
        Chamber pressure p, Pa gauge.
    P : SymbolicParameters
        Rig parameters (cavitation and air-release pressures, cavitated modulus ratio).

    Returns
    -------
    ca.SX
        Ratio β_eff/β in [s_min, 1], dimensionless.
    """
    r = (pressure - P.cavitation_pressure) / (P.air_release_pressure - P.cavitation_pressure)
    r = ca.fmin(ca.fmax(r, 0), 1)
    s_min = P.cavitated_bulk_modulus_ratio
    return s_min + (1 - s_min) * r**2 * (3 - 2 * r)


def chamber_volumes(position: ca.SX, P: SymbolicParameters) -> tuple[ca.SX, ca.SX]:
    """Chamber volumes V1 = V01 + A1·x_L and V2 = V02 + A2·(L − x_L), m³.

    Eq. (19) and the physically right form of eq. (20): the paper's V_L2 uses A1 where
    the rod-side area A2 is meant. V02 is the dead volume at full extension, so the
    paper's V_L02 (volume at x_L = 0) equals V02 + A2·L.

    Parameters
    ----------
    position : ca.SX
        Rod extension x_L, m (0 retracted, L extended).
    P : SymbolicParameters
        Rig parameters (dead volumes, areas, stroke).

    Returns
    -------
    tuple of ca.SX
        ``(V1, V2)``: cap-side and rod-side chamber volumes, m³.
    """
    v1 = P.dead_volume_cap + P.piston_area * position
    v2 = P.dead_volume_rod + P.annulus_area * (P.stroke - position)
    return v1, v2


def friction_force(velocity: ca.SX, P: SymbolicParameters, form: str = "exact") -> ca.SX:
    """Friction opposing motion: viscous b·v (eq. 21) + optional Coulomb/Stribeck, N.

    The Coulomb and Stribeck terms switch sign through tanh(v/v_s), v_s the friction
    smoothing velocity.

    Parameters
    ----------
    velocity : ca.SX
        Rod velocity v_L, m/s.
    P : SymbolicParameters
        Rig parameters (viscous, Coulomb and Stribeck friction, smoothing velocity).
    form : {"exact", "polynomial"}
        How the tanh is written (:data:`SMOOTH_FORMS`; the Stribeck term's Gaussian stays
        exp in both).

    Returns
    -------
    ca.SX
        Friction force, N, with the sign of the velocity (it enters eq. 21 with a minus).
    """
    direction = smooth_sign(velocity / P.friction_smoothing_velocity, form)
    stribeck = P.stribeck_excess * exp_of_negative((velocity / P.stribeck_velocity) ** 2)
    return P.viscous_friction * velocity + (P.coulomb_friction + stribeck) * direction


def end_stop_force(position: ca.SX, velocity: ca.SX, P: SymbolicParameters,
                   form: str = "exact") -> ca.SX:
    """Contact force of the stroke end stops at 0 and L (positive pushes outward), N.

    Smooth spring–damper contacts: penetration measured by w·softplus(·/w), damping
    switched on by the logistic function of the same argument.

    Parameters
    ----------
    position : ca.SX
        Rod extension x_L, m.
    velocity : ca.SX
        Rod velocity v_L, m/s.
    P : SymbolicParameters
        Rig parameters (stroke, end-stop width, stiffness and damping).
    form : {"exact", "polynomial"}
        How the softplus and the logistic are written (:data:`SMOOTH_FORMS`).

    Returns
    -------
    ca.SX
        Contact force on the rod, N (positive in the extending direction, i.e. pushing
        back from the retracted stop; negative at the extended stop).
    """
    w = P.end_stop_width
    below = (0 - position) / w
    beyond = (position - P.stroke) / w
    spring = P.end_stop_stiffness * w * (softplus(below, form) - softplus(beyond, form))
    engaged = ((1 + smooth_sign(below / 2, form)) / 2
               + (1 + smooth_sign(beyond / 2, form)) / 2)  # logistic
    return spring - P.end_stop_damping * velocity * engaged


SPOOL_STOP_WIDTH = 2e-4
"""Onset of the spools' travel limit, in units of rated travel."""


def spool_stop_penetration(spool: ca.SX, form: str = "exact") -> ca.SX:
    """softplus((x_v − 1)/w) − softplus((−1 − x_v)/w), w = :data:`SPOOL_STOP_WIDTH`, with
    one softplus: sign(x_v)·softplus((|x_v| − 1)/w).

    The same number in double precision: the argument of the far stop is at most
    −1/w = −5 000, where exp underflows to exactly 0 and that softplus is exactly 0;
    (|x_v| − 1) equals both (x_v − 1) and −(−1 − x_v) bit for bit on its side. Half the
    exp and log1p calls of the spool models (the controller's step evaluates them 32
    times per sample).

    Parameters
    ----------
    spool : ca.SX
        Spool position x_v, units of rated travel.
    form : {"exact", "polynomial"}
        How the softplus is written (:data:`SMOOTH_FORMS`).

    Returns
    -------
    ca.SX
        The penetration into the travel stops, in units of w (positive beyond +1,
        negative beyond −1).
    """
    return ca.sign(spool) * softplus((ca.fabs(spool) - 1) / SPOOL_STOP_WIDTH, form)


def spool_acceleration(
    spool: ca.SX, spool_velocity: ca.SX, command: ca.SX, gain: ca.SX,
    natural_frequency: ca.SX, damping: ca.SX, P: SymbolicParameters, form: str = "exact"
) -> ca.SX:
    """Second-order servo valve, eqs. (17)–(18), with travel limited to [−1, 1].

    ẍ_v = ω²(K_s·sat(u) − x_v) − 2ξω·ẋ_v − spool stop. The amplifier saturates the
    command to [−1, 1]; a stiff smooth stop holds the spool within its rated travel.
    The paper prints 2ξ·ẋ_v in (17)–(18); its own c7 = −2ω_vξ_v shows 2ξω is meant.

    Parameters
    ----------
    spool : ca.SX
        Spool position x_v, units of rated travel.
    spool_velocity : ca.SX
        Spool velocity ẋ_v, rated travel per second (1/s).
    command : ca.SX
        Valve command u, normalised (saturated to [−1, 1] here).
    gain : ca.SX
        Valve gain K_s, spool opening per unit command (dimensionless).
    natural_frequency : ca.SX
        Valve natural frequency ω_v, rad/s.
    damping : ca.SX
        Valve damping ratio ξ_v, dimensionless.
    P : SymbolicParameters
        Rig parameters (the spool stop frequency ratio).
    form : {"exact", "polynomial"}
        How the stop's softplus is written (:data:`SMOOTH_FORMS`).

    Returns
    -------
    ca.SX
        Spool acceleration ẍ_v, rated travel per second squared (1/s²).
    """
    w2 = natural_frequency**2
    sat_u = ca.fmin(ca.fmax(command, -1), 1)
    stop = (P.spool_stop_frequency_ratio * w2 * SPOOL_STOP_WIDTH
            * spool_stop_penetration(spool, form))
    return w2 * (gain * sat_u - spool) - 2 * damping * natural_frequency * spool_velocity - stop
