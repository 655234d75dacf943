"""Symbolic (sympy) derivation of the paper's §2 damping analysis, eqs. (4)–(16).

Independent of CasADi and of :mod:`smehs_sym.plant.model`: the linearised equations are
written here with symbols for their coefficients and solved by sympy. The numbers that
the CasADi linearisation gives for K_q, K_c, V1, … are substituted afterwards (in
:mod:`smehs_sym.paper.damping_study`), so that the two routes check each other.

Linearised equations (deviation variables, Laplace domain, zero initial state)
------------------------------------------------------------------------------
* (4)  Q1 = K_q·X_v − K_c·P1, K_q = ∂q1/∂x_v1 (m³/s per unit spool), K_c = −∂q1/∂p1
  (m³/(s·Pa)). The paper prints q1 = K_v1(K_q1·x_v1 − K_c1·ΔP1); with ΔP1 = p_s − p1
  that sign is wrong (flow rises with the pressure drop) and the K_v1 factor only
  renames the coefficients, so the dimensional form above is used.
* (6)  (V1/β)·s·P1 = Q1 − A1·s·X − C_i·(P1 − P2) (cylinder leakage C_i as in eq. 19;
  the paper's assumption 1 sets it to zero).
* (7)  m·s²·X = A1·P1 − A2·P2 − b·s·X − F.
* (11) P2 = P2_set + K_a·s²·X, K_a in Pa·s²/m (the paper's "K_a" added to m is the
  added mass m_a = K_a·A2).

The characteristic polynomial is s·(c2·s² + c1·s + c0); the hydraulic mode is the
quadratic factor: ω² = c0/c2, ζ = c1/(2√(c0·c2)), decay rate σ = ζ·ω = c1/(2·c2).

The paper's printed equations (8)–(10), (12)–(16) are transcribed in
:func:`paper_claims` exactly as printed (typesetting errors included) and compared with
the derivation in :func:`check_paper_claims`.

This is the extending case (Fig. 2 of the paper: the cap side meters in, p2 damps).
Retraction, where the roles swap (Fig. 3), is derived beside it from its own equations
in :mod:`smehs_sym.paper.derivation_retract`.
"""

from __future__ import annotations

import functools
import random
from collections.abc import Callable
from dataclasses import dataclass
from typing import ClassVar

import sympy as sp

# --- Symbols -----------------------------------------------------------------------

s = sp.Symbol("s")
K_q = sp.Symbol("K_q", positive=True)
K_c = sp.Symbol("K_c", positive=True)
C_i = sp.Symbol("C_i", nonnegative=True)
A_1 = sp.Symbol("A_1", positive=True)
A_2 = sp.Symbol("A_2", positive=True)
beta_e = sp.Symbol("beta_e", positive=True)
V_1 = sp.Symbol("V_1", positive=True)
m = sp.Symbol("m", positive=True)
b = sp.Symbol("b", nonnegative=True)
K_a = sp.Symbol("K_a", real=True)
m_a = sp.Symbol("m_a", real=True)
"""Added mass m_a = K_a·A2 (the paper's K_a in eqs. 13–16)."""

COEFFICIENTS: tuple[sp.Symbol, ...] = (K_q, K_c, C_i, A_1, A_2, beta_e, V_1, m, b, K_a)
"""Order of the numeric arguments of the evaluators (:meth:`Derivation.evaluator`)."""

COEFFICIENT_UNITS: dict[str, str] = {
    "K_q": "m^3/s", "K_c": "m^3/(s*Pa)", "C_i": "m^3/(s*Pa)", "A_1": "m^2", "A_2": "m^2",
    "beta_e": "Pa", "V_1": "m^3", "m": "kg", "b": "N*s/m", "K_a": "Pa*s^2/m",
}

# Laplace-domain signals (deviations).
X, P1, P2, Q1, Xv, F, P2set = sp.symbols("X P_1 P_2 Q_1 X_v F P_2set")

PAPER_ASSUMPTIONS = {b: 0, C_i: 0}
"""§2 assumption 1: viscous damping and cylinder leakage ignored."""


@dataclass(frozen=True)
class ModeClosedForm:
    """Closed forms of the hydraulic mode of one linear model.

    Attributes
    ----------
    characteristic : sympy.Expr
        Characteristic polynomial (determinant of the linear equations) in s.
    quadratic : tuple of sympy.Expr
        (c2, c1, c0) of its quadratic factor c2·s² + c1·s + c0.
    omega, zeta, decay_rate : sympy.Expr
        ω = √(c0/c2) (rad/s), ζ = c1/(2√(c0c2)), σ = ζω = c1/(2c2) (1/s).
    """

    characteristic: sp.Expr
    quadratic: tuple[sp.Expr, sp.Expr, sp.Expr]
    omega: sp.Expr
    zeta: sp.Expr
    decay_rate: sp.Expr


@dataclass(frozen=True)
class _ClosedForms:
    """What the extending and the retracting derivations share: their first fields
    (documented by each), their ``meter_in`` and ``ads`` modes as numpy functions of
    :attr:`_COEFFICIENTS`, and their ``results()`` as plain text."""

    transfer_meter_in: dict[str, sp.Expr]
    transfer_ads: dict[str, sp.Expr]
    meter_in: ModeClosedForm
    ads: ModeClosedForm
    meter_in_paper: ModeClosedForm
    ads_paper: ModeClosedForm
    frequency_ratio: sp.Expr
    damping_ratio_ratio: sp.Expr
    decay_rate_ratio: sp.Expr

    _COEFFICIENTS: ClassVar[tuple[sp.Symbol, ...]] = ()

    def evaluator(self, which: str) -> Callable[..., tuple[float, float, float]]:
        """Numeric (ω, ζ, σ) of ``which`` ∈ {"meter_in", "ads"} as a numpy function.

        Parameters
        ----------
        which : str
            "meter_in" (meter-out pressure held) or "ads" (meter-out pressure
            P_set − K_a·s²·X).

        Returns
        -------
        callable
            ``f(*args) -> (ω rad/s, ζ, σ 1/s)``, arguments in the order of the
            derivation's coefficients (:data:`COEFFICIENTS` extending,
            ``RETRACT_COEFFICIENTS`` retracting; SI units); arrays broadcast.
        """
        mode = {"meter_in": self.meter_in, "ads": self.ads}[which]
        return _lambdify(mode, self._COEFFICIENTS)

    def as_text(self) -> str:
        """All derived relations as plain text.

        Returns
        -------
        str
        """
        return "\n".join(f"{label}:\n    {sp.sstr(expr)}" for label, expr in self.results())


@dataclass(frozen=True)
class Derivation(_ClosedForms):
    """The derived transfer functions and closed forms, without and with ADS.

    Attributes
    ----------
    transfer_meter_in : dict
        X/X_v, X/P2, X/F of the reduced model (the paper's eq. 8), rational in s.
    transfer_ads : dict
        X/X_v, X/P2_set, X/F with ADS, eq. (11) substituted (the paper's eq. 12).
    meter_in, ads : ModeClosedForm
        Hydraulic mode without ADS (ω_h, ζ_h) and with ADS (ω_h3, ζ_h3), general
        (with b and C_i).
    meter_in_paper, ads_paper : ModeClosedForm
        The same under the paper's assumption 1 (b = C_i = 0).
    frequency_ratio, damping_ratio_ratio, decay_rate_ratio : sympy.Expr
        ω_h3/ω_h, ζ_h3/ζ_h and σ_h3/σ_h under the paper's assumptions, in m and m_a.
    omega_two_chamber : sympy.Expr
        Lossless natural frequency with both chambers closed,
        √(β(A1²/V1 + A2²/V2)/m), from the 4-state equations (symbols V_2).
    """

    omega_two_chamber: sp.Expr

    _COEFFICIENTS = COEFFICIENTS

    def results(self) -> list[tuple[str, sp.Expr]]:
        """The derived relations as (label, expression) pairs, for printing.

        Returns
        -------
        list of tuple
            ``(label, sympy expression)`` of the transfer functions (8), (12), the general
            and the paper-assumption ω, ζ and decay rates, their ratios and the two-chamber ω.
        """
        mi, ad = self.meter_in, self.ads
        mp, ap = self.meter_in_paper, self.ads_paper
        return [
            ("x_L/x_v1 (eq. 8)", self.transfer_meter_in["x_v1"]),
            ("x_L/p2 (eq. 8)", self.transfer_meter_in["p2"]),
            ("x_L/f_L (eq. 8)", self.transfer_meter_in["f_L"]),
            ("x_L/x_v1 with ADS (eq. 12)", self.transfer_ads["x_v1"]),
            ("x_L/f_L with ADS (eq. 12)", self.transfer_ads["f_L"]),
            ("omega_h (general)", mi.omega),
            ("zeta_h (general)", mi.zeta),
            ("decay rate zeta_h*omega_h (general)", mi.decay_rate),
            ("omega_h3 (general)", ad.omega),
            ("zeta_h3 (general)", ad.zeta),
            ("decay rate zeta_h3*omega_h3 (general)", ad.decay_rate),
            ("omega_h (b = C_i = 0, cf. eq. 9)", mp.omega),
            ("zeta_h (b = C_i = 0, cf. eq. 10)", mp.zeta),
            ("omega_h3 (b = C_i = 0, cf. eq. 13)", ap.omega),
            ("zeta_h3 (b = C_i = 0, cf. eq. 14)", ap.zeta),
            ("omega_h3/omega_h (b = C_i = 0, cf. eq. 15)", self.frequency_ratio),
            ("zeta_h3/zeta_h (b = C_i = 0, cf. eq. 16)", self.damping_ratio_ratio),
            ("decay-rate ratio (b = C_i = 0)", self.decay_rate_ratio),
            ("omega, two closed chambers (lossless)", self.omega_two_chamber),
        ]

    def as_latex(self) -> str:
        """All derived relations as LaTeX display equations.

        Returns
        -------
        str
            One ``% label`` comment line and one display equation per relation of
            :meth:`results`.
        """
        return "\n".join(
            f"% {label}\n\\[ {sp.latex(expr)} \\]" for label, expr in self.results()
        )


def _mode(det: sp.Expr) -> ModeClosedForm:
    poly = sp.Poly(sp.expand(det), s)
    if poly.coeff_monomial(1) != 0:
        raise ArithmeticError(f"characteristic polynomial has no root at s = 0: {det}")
    quad = sp.Poly(sp.cancel(sp.expand(det) / s), s)
    if quad.degree() != 2:
        raise ArithmeticError(f"expected s times a quadratic, got {det}")
    c2, c1, c0 = (sp.factor(quad.coeff_monomial(s**k)) for k in (2, 1, 0))
    # Monic form s² + a1·s + a0 (the determinant's overall sign is arbitrary).
    a1, a0 = sp.factor(c1 / c2), sp.factor(c0 / c2)
    omega = sp.sqrt(a0)
    zeta = sp.factor(a1 / 2) / omega
    decay = sp.factor(a1 / 2)
    return ModeClosedForm(det, (c2, c1, c0), omega, zeta, decay)


def _mode_with_ads(det: sp.Expr, area: sp.Symbol = A_2) -> ModeClosedForm:
    """:func:`_mode`, simplified with the effective mass m + K_a·area known positive
    (area A2 extending, where p2 damps; A1 retracting, where p1 damps)."""
    m_eff = sp.Symbol("m_eff", positive=True)
    mode = _mode(sp.expand(det.subs(K_a, (m_eff - m) / area)))

    def back(e: sp.Expr) -> sp.Expr:
        return sp.factor(sp.simplify(e)).subs(m_eff, m + area * K_a)

    return ModeClosedForm(
        det, tuple(back(c) for c in mode.quadratic), back(mode.omega), back(mode.zeta),
        back(mode.decay_rate),
    )


def _meter_in_equations() -> list[sp.Eq]:
    return [
        sp.Eq(Q1, K_q * Xv - K_c * P1),  # (4)
        sp.Eq(V_1 / beta_e * s * P1, Q1 - A_1 * s * X - C_i * (P1 - P2)),  # (6), (19)
        sp.Eq(m * s**2 * X, A_1 * P1 - A_2 * P2 - b * s * X - F),  # (7)
    ]


def _solve(eqs: list[sp.Eq], unknowns: list[sp.Symbol],
           inputs: dict[str, sp.Symbol]) -> tuple[dict[str, sp.Expr], sp.Expr]:
    """Transfer functions X/input and the determinant of the linear equations."""
    matrix, rhs = sp.linear_eq_to_matrix([e.lhs - e.rhs for e in eqs], unknowns)
    det = sp.factor(matrix.det())
    sol = sp.solve(eqs, unknowns, dict=True)[0]
    x = sp.expand(sol[X])
    tf = {name: sp.factor(sp.together(x.coeff(sym))) for name, sym in inputs.items()}
    return tf, det


@functools.cache
def derive() -> Derivation:
    """Derive eqs. (8)–(16) from the linearised equations (4)–(7), (11).

    Returns
    -------
    Derivation
        The transfer functions, the closed-form modes (general and with b = C_i = 0)
        and their ratios (cached: derived once per process).
    """
    eqs = _meter_in_equations()
    tf_mi, det_mi = _solve(eqs, [X, P1, Q1], {"x_v1": Xv, "p2": P2, "f_L": F})
    eqs_ads = eqs + [sp.Eq(P2, P2set + K_a * s**2 * X)]  # (11)
    tf_ads, det_ads = _solve(eqs_ads, [X, P1, Q1, P2],
                             {"x_v1": Xv, "p2_set": P2set, "f_L": F})
    mi, ad = _mode(det_mi), _mode_with_ads(det_ads)
    mp = _mode(det_mi.subs(PAPER_ASSUMPTIONS))
    ap = _mode_with_ads(det_ads.subs(PAPER_ASSUMPTIONS))
    to_mass = {K_a: m_a / A_2}
    ratio_w = sp.simplify((ap.omega / mp.omega).subs(to_mass))
    ratio_z = sp.simplify((ap.zeta / mp.zeta).subs(to_mass))
    ratio_d = sp.simplify((ap.decay_rate / mp.decay_rate).subs(to_mass))
    return Derivation(
        transfer_meter_in=tf_mi, transfer_ads=tf_ads, meter_in=mi, ads=ad,
        meter_in_paper=mp, ads_paper=ap, frequency_ratio=ratio_w,
        damping_ratio_ratio=ratio_z, decay_rate_ratio=ratio_d,
        omega_two_chamber=_two_chamber_frequency(),
    )


V_2 = sp.Symbol("V_2", positive=True)


def _two_chamber_frequency() -> sp.Expr:
    """ω of X, P1, P2 with both chambers closed (K_c = C_i = b = 0, valves shut)."""
    eqs = [
        sp.Eq(V_1 / beta_e * s * P1, -A_1 * s * X),
        sp.Eq(V_2 / beta_e * s * P2, A_2 * s * X),
        sp.Eq(m * s**2 * X, A_1 * P1 - A_2 * P2 - F),
    ]
    matrix, _ = sp.linear_eq_to_matrix([e.lhs - e.rhs for e in eqs], [X, P1, P2])
    det = sp.Poly(sp.expand(matrix.det()), s)
    # det = s²·(c4·s² + c2): the lossless oscillator is the factor c4·s² + c2.
    c4, c2 = det.coeff_monomial(s**4), det.coeff_monomial(s**2)
    if det.degree() != 4 or any(det.coeff_monomial(s**k) != 0 for k in (3, 1, 0)):
        raise ArithmeticError(f"unexpected two-chamber characteristic polynomial {det}")
    return sp.sqrt(sp.factor(c2 / c4))


@functools.cache
def _lambdify(mode: ModeClosedForm, coefficients: tuple[sp.Symbol, ...]
              ) -> Callable[..., tuple[float, float, float]]:
    return sp.lambdify(coefficients, (mode.omega, mode.zeta, mode.decay_rate), "numpy")


# --- The paper's printed equations, transcribed as printed ----------------------------

A_printed = sp.Symbol("A", positive=True)  # eq. (8) prints 1/A^2 (A undefined)
omega_h, zeta_h, omega_h3, zeta_h3 = sp.symbols("omega_h zeta_h omega_h3 zeta_h3",
                                                positive=True)
K_a_paper = sp.Symbol("K_a", positive=True)
"""The paper's K_a (> 0 in its text): added to m as a mass in (13)–(16), so in kg; it
equals m_a. A different sympy symbol from the SI :data:`K_a` (other assumptions)."""
K_q1, K_c1 = sp.symbols("K_q1 K_c1", positive=True)
x_l, x_v1, x_v, p_2, f_l = sp.symbols("x_L x_v1 x_v p_2 f_L")


@dataclass(frozen=True)
class PaperClaim:
    """One printed equation of the paper, as printed (typesetting errors kept).

    Attributes
    ----------
    label : str
        Equation number, e.g. "(13)".
    equation : sympy.Eq
        The printed equation.
    remark : str
        What is wrong or ambiguous in the print (empty when nothing is).
    reading : sympy.Eq
        What the equation presumably means (typesetting errors undone); checked against
        the derivation in :func:`check_paper_claims`.
    """

    label: str
    equation: sp.Eq
    remark: str
    reading: sp.Eq


@functools.cache
def paper_claims() -> tuple[PaperClaim, ...]:
    """Eqs. (8), (9), (10), (12)–(16) exactly as printed in Lin et al. (2020), §2.

    K_a here is the paper's symbol (a mass, kg, since (13)–(16) add it to m).

    Returns
    -------
    tuple of PaperClaim
        The printed equations with their remarks and readings, in the paper's order.
    """
    den8 = s**2 * (1 / omega_h**2 + 2 * zeta_h / omega_h * s + 1)
    num8 = K_q1 / A_1 * x_v1 - 1 / A_printed**2 * (K_c1 + V_1 / beta_e * s) * (
        A_2 * p_2 + f_l)
    den8_read = s * (s**2 / omega_h**2 + 2 * zeta_h / omega_h * s + 1)
    num8_read = K_q1 / A_1 * x_v1 - 1 / A_1**2 * (K_c1 + V_1 / beta_e * s) * (
        A_2 * p_2 + f_l)
    den12 = s * (2 / omega_h3**2 + 1 / (2 * zeta_h3) * s + 1)
    num12 = K_a_paper / A_1 * x_v - f_l / A_1**2 * (V_1 / beta_e * s + K_c)
    den12_read = s * (s**2 / omega_h3**2 + 2 * zeta_h3 / omega_h3 * s + 1)
    num12_read = K_q1 / A_1 * x_v - f_l / A_1**2 * (V_1 / beta_e * s + K_c)
    w9 = sp.Eq(omega_h, A_1 * sp.sqrt(beta_e / (V_1 * m)))
    z10 = sp.Eq(zeta_h, K_c / (2 * A_1) * sp.sqrt(beta_e * m / V_1))
    m3 = m + K_a_paper
    return (
        PaperClaim("(8)", sp.Eq(x_l, num8 / den8),
                   "denominator printed s^2(1/w^2 + 2z s/w + 1): s(s^2/w^2 + 2z s/w + 1) "
                   "is meant; 1/A^2 where 1/A1^2 is meant",
                   sp.Eq(x_l, num8_read / den8_read)),
        PaperClaim("(9)", w9, "", w9),
        PaperClaim("(10)", z10, "holds with b = 0 (assumption 1)", z10),
        PaperClaim("(12)", sp.Eq(x_l, num12 / den12),
                   "numerator K_a/A1*x_v where K_q1/A1*x_v1 is meant; denominator "
                   "2/w^2 and 1/(2z)*s where s^2/w^2 and 2z/w*s are meant",
                   sp.Eq(x_l, num12_read / den12_read)),
        PaperClaim("(13)", sp.Eq(omega_h3, sp.sqrt(A_1**2 * beta_e / (V_1 * m3)) / omega_h3),
                   "omega_h3 on both sides; read literally it is a fourth root, not a "
                   "frequency",
                   sp.Eq(omega_h3, sp.sqrt(A_1**2 * beta_e / (V_1 * m3)))),
        PaperClaim("(14)", sp.Eq(zeta_h3, (K_c / (2 * A_1)) / (beta_e * m / V_1)
                                 + (K_c / (2 * A_1)) / (beta_e * K_a_paper / V_1)),
                   "dimensionally inconsistent (each term has units m^6*s^3/kg^3, "
                   "not 1); undefined at K_a = 0",
                   sp.Eq(zeta_h3, K_c / (2 * A_1) * sp.sqrt(beta_e * m3 / V_1))),
        PaperClaim("(15)", sp.Eq(omega_h3 / omega_h, m / m3),
                   "square root missing: sqrt(m/(m + m_a)) follows from (9) and (13)",
                   sp.Eq(omega_h3 / omega_h, sp.sqrt(m / m3))),
        PaperClaim("(16)", sp.Eq(zeta_h3 / zeta_h, m3 / m),
                   "square root missing: sqrt((m + m_a)/m) follows for b = 0",
                   sp.Eq(zeta_h3 / zeta_h, sp.sqrt(m3 / m))),
    )


def paper_claims_latex() -> str:
    """The printed equations as LaTeX.

    Returns
    -------
    str
        One ``% eq. (n)`` line and one display equation per printed equation.
    """
    return "\n".join(f"% eq. {c.label}\n\\[ {sp.latex(c.equation)} \\]"
                     for c in paper_claims())


def paper_claims_text() -> str:
    """The printed equations as plain text, with the remarks.

    Returns
    -------
    str
        One ``eq. (n): lhs = rhs`` line per equation, with a ``note:`` line for its
        remark.
    """
    lines = []
    for c in paper_claims():
        lines.append(f"eq. {c.label}: {sp.sstr(c.equation.lhs)} = {sp.sstr(c.equation.rhs)}")
        if c.remark:
            lines.append(f"    note: {c.remark}")
    return "\n".join(lines)


@dataclass(frozen=True)
class PrintedValues:
    """The printed formulas evaluated literally at one set of numbers.

    Attributes
    ----------
    omega_h_eq9, zeta_h_eq10 : float
        Eqs. (9), (10).
    omega_h3_eq13 : float
        Eq. (13) solved for ω_h3 as printed: (A1²β/(V1(m+K_a)))^(1/4).
    zeta_h3_eq14 : float or None
        Eq. (14) as printed (None at K_a = 0, where it divides by zero).
    omega_h3_eq15, zeta_h3_eq16 : float
        ω_h·m/(m+K_a) and ζ_h·(m+K_a)/m from (15), (16) with (9), (10).
    """

    omega_h_eq9: float
    zeta_h_eq10: float
    omega_h3_eq13: float
    zeta_h3_eq14: float | None
    omega_h3_eq15: float
    zeta_h3_eq16: float


def evaluate_paper_claims(*, K_c_value: float, A_1_value: float, beta_value: float,
                          V_1_value: float, m_value: float,
                          added_mass_value: float) -> PrintedValues:
    """Evaluate (9), (10), (13)–(16) exactly as printed.

    The paper's K_a is a mass (it is added to m): pass the added mass m_a = K_a·A2 in kg.

    Parameters
    ----------
    K_c_value : float
        Flow-pressure coefficient K_c of valve 1, m³/(s·Pa).
    A_1_value : float
        Piston area A1, m².
    beta_value : float
        Effective bulk modulus β_e, Pa.
    V_1_value : float
        Cap-side chamber volume V1, m³.
    m_value : float
        Moving mass m, kg.
    added_mass_value : float
        The paper's K_a read as the added mass m_a, kg (0: no ADS).

    Returns
    -------
    PrintedValues
        ω in rad/s and ζ (1) of each printed equation (eq. (14)'s ζ None at m_a = 0).
    """
    claims = {c.label: c.equation for c in paper_claims()}
    vals = {K_c: K_c_value, A_1: A_1_value, beta_e: beta_value, V_1: V_1_value,
            m: m_value, K_a_paper: added_mass_value}
    w9 = float(claims["(9)"].rhs.subs(vals))
    z10 = float(claims["(10)"].rhs.subs(vals))
    sol13 = sp.solve(claims["(13)"].subs(vals), omega_h3)
    w13 = float(max(sp.re(v) for v in sol13 if v.is_real))
    if added_mass_value == 0:
        z14 = None
    else:
        z14 = float(claims["(14)"].rhs.subs(vals))
    w15 = float(sp.solve(claims["(15)"].subs(vals).subs(omega_h, w9), omega_h3)[0])
    z16 = float(sp.solve(claims["(16)"].subs(vals).subs(zeta_h, z10), zeta_h3)[0])
    return PrintedValues(w9, z10, w13, z14, w15, z16)


def _identical(a: sp.Expr, b_: sp.Expr) -> bool:
    """Is a ≡ b? Disproved at random positive points (40 digits), else proved by simplify.

    All free symbols are treated as positive (m_a too: ADS adds mass in the paper).
    """
    diff = a - b_
    symbols = sorted(a.free_symbols | b_.free_symbols, key=lambda v: v.name)
    rng = random.Random(12345)
    for _ in range(3):
        point = {v: sp.Rational(rng.randint(1, 997), rng.randint(1, 97)) for v in symbols}
        value = complex(sp.N(diff.subs(point), 40))
        scale = abs(complex(sp.N(a.subs(point), 40))) + abs(complex(sp.N(b_.subs(point), 40)))
        if not abs(value) <= 1e-30 * scale:
            return False
    positive = {v: sp.Symbol(v.name, positive=True) for v in symbols}
    return sp.simplify(diff.subs(positive)) == 0


@dataclass(frozen=True)
class ClaimCheck:
    """Does a printed equation agree with the derivation (symbolically)?

    Compared under the paper's assumptions (b = C_i = 0), the paper's K_a read as the
    added mass m_a = K_a·A2, and ω_h, ζ_h, ω_h3, ζ_h3 inside (8), (12) replaced by the
    derived closed forms.

    Attributes
    ----------
    label : str
        Equation number.
    holds_as_printed : bool
        The printed relation is identical to the derived one.
    holds_as_read : bool
        The reading (typesetting errors undone, :attr:`PaperClaim.reading`) is.
    derived, printed, read : sympy.Expr
        The derived, printed and read right-hand sides (solved for the printed
        left-hand side where it also appears on the right, eq. 13).
    """

    label: str
    holds_as_printed: bool
    holds_as_read: bool
    derived: sp.Expr
    printed: sp.Expr
    read: sp.Expr


def _rhs(eq: sp.Eq) -> sp.Expr:
    """Right-hand side, solved for the left-hand symbol if it appears on both sides."""
    if isinstance(eq.lhs, sp.Symbol) and eq.rhs.has(eq.lhs):
        sol = sp.solve(eq, eq.lhs)  # positive symbol: the positive root only
        if len(sol) != 1:
            raise ArithmeticError(f"{eq} has solutions {sol}")
        return sol[0]
    return eq.rhs


@functools.cache
def check_paper_claims() -> tuple[ClaimCheck, ...]:
    """Compare each printed equation, and its reading, with the derivation.

    Returns
    -------
    tuple of ClaimCheck
        Per printed equation: whether it holds as printed and as read (symbolically,
        under b = C_i = 0).
    """
    d = derive()
    mp, ap = d.meter_in_paper, d.ads_paper
    m_pos = sp.Symbol("m_a", positive=True)  # the paper's ADS adds mass
    si_to_mass = {K_a: m_pos / A_2, m_a: m_pos}
    to_ours = {A_printed: A_1, K_q1: K_q, K_c1: K_c, x_v: Xv, x_v1: Xv, p_2: P2, f_l: F,
               K_a_paper: m_pos}
    modes = {omega_h: mp.omega, zeta_h: mp.zeta, omega_h3: ap.omega, zeta_h3: ap.zeta}

    def tf(which: dict[str, sp.Expr], inputs: tuple[tuple[str, sp.Symbol], ...]) -> sp.Expr:
        return sum((which[k] * sym).subs(PAPER_ASSUMPTIONS) for k, sym in inputs)

    derived = {
        "(8)": tf(d.transfer_meter_in, (("x_v1", Xv), ("p2", P2), ("f_L", F))),
        "(9)": mp.omega, "(10)": mp.zeta,
        "(12)": tf(d.transfer_ads, (("x_v1", Xv), ("f_L", F))),
        "(13)": ap.omega, "(14)": ap.zeta,
        "(15)": d.frequency_ratio, "(16)": d.damping_ratio_ratio,
    }

    def ours(e: sp.Expr) -> sp.Expr:
        return e.subs(to_ours).subs(modes).subs(si_to_mass)

    checks = []
    for claim in paper_claims():
        want = derived[claim.label].subs(si_to_mass)
        printed = ours(_rhs(claim.equation))
        read = ours(_rhs(claim.reading))
        checks.append(ClaimCheck(claim.label, _identical(printed, want),
                                 _identical(read, want), want, printed, read))
    return tuple(checks)
