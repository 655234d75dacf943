"""Symbolic (sympy) derivation of the damping analysis for retraction (the paper's Fig. 3).

The paper derives eqs. (4)–(16) for extension only: the cap side meters in and the rod
side's pressure force p2·A2 damps (:mod:`smehs_sym.paper.derivation`). Retracting, the
roles swap: valve 2 meters into the rod side (chamber 2), valve 1 meters out of the cap
side (chamber 1) and regulates p1, and ADS acts on p1. Written here from their own
equations, with the extending derivation's symbols, independent of CasADi:

* (5)  Q2 = K_q2·X_v2 − K_c2·P2, K_q2 = ∂q2/∂x_v2, K_c2 = −∂q2/∂p2 (valve 2 at the
  retracting operating point, spool open to supply).
* (20) (V2/β)·s·P2 = Q2 + A2·s·X + C_i·(P1 − P2) (x_L falls, the rod side fills).
* (7)  m·s²·X = A1·P1 − A2·P2 − b·s·X − F (the same force balance).
* ADS on the meter-out pressure p1: P1 = P1_set − K_a·s²·X. The sign is the opposite
  of eq. (11) because p1·A1 pushes the other way; in the force balance it gives
  (m + K_a·A1)·s²·X, so the added mass is m_a = K_a·A1 (A1 > A2: a given K_a adds
  A1/A2 times the mass it adds extending).

The characteristic polynomial is again s·(c2·s² + c1·s + c0). Under the paper's
assumption 1 (b = C_i = 0) the retracting forms are the extending ones with chamber 2's
area, volume and valve coefficient: ω_h = A2·√(β/(V2·m)), ζ_h = K_c2/(2A2)·√(βm/V2),
and with ADS m → m + K_a·A1. :func:`retract_forms` lists them beside the paper's
printed equations: (15) and (16), read with their square roots, hold unchanged for
retraction with m_a = K_a·A1; (9), (10), (13), (14) with chamber 2's quantities are
new (the paper prints extension only). :func:`check_mirror` proves the general forms
(with b and C_i) equal the extending ones under the swap A1 ↔ A2, V1 → V2,
K_q → K_q2, K_c → K_c2 — a second, symbolic route.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import sympy as sp

from smehs_sym.paper.derivation import (
    A_1,
    A_2,
    P1,
    P2,
    PAPER_ASSUMPTIONS,
    V_1,
    V_2,
    C_i,
    F,
    K_a,
    K_a_paper,
    K_c,
    K_q,
    ModeClosedForm,
    X,
    _ClosedForms,
    _identical,
    _mode,
    _mode_with_ads,
    _rhs,
    _solve,
    b,
    beta_e,
    derive,
    m,
    m_a,
    omega_h,
    omega_h3,
    paper_claims,
    s,
    zeta_h,
    zeta_h3,
)

K_q2 = sp.Symbol("K_q2", positive=True)
K_c2 = sp.Symbol("K_c2", positive=True)
Q2, Xv2, P1set = sp.symbols("Q_2 X_v2 P_1set")

RETRACT_COEFFICIENTS: tuple[sp.Symbol, ...] = (K_q2, K_c2, C_i, A_1, A_2, beta_e, V_2, m,
                                               b, K_a)
"""Order of the numeric arguments of :meth:`RetractDerivation.evaluator`."""

RETRACT_COEFFICIENT_UNITS: dict[str, str] = {
    "K_q2": "m^3/s", "K_c2": "m^3/(s*Pa)", "C_i": "m^3/(s*Pa)", "A_1": "m^2",
    "A_2": "m^2", "beta_e": "Pa", "V_2": "m^3", "m": "kg", "b": "N*s/m",
    "K_a": "Pa*s^2/m",
}

MIRROR = {A_1: A_2, A_2: A_1, V_1: V_2, K_q: K_q2, K_c: K_c2}
"""Extending → retracting: the swap that maps the extending closed forms onto these."""


@dataclass(frozen=True)
class RetractDerivation(_ClosedForms):
    """Transfer functions and closed forms of retraction, without and with ADS on p1.

    Attributes
    ----------
    transfer_meter_in : dict
        X/X_v2, X/P1, X/F of the reduced model (p1 held by valve 1).
    transfer_ads : dict
        X/X_v2, X/P1_set, X/F with P1 = P1_set − K_a·s²·X.
    meter_in, ads : ModeClosedForm
        Hydraulic mode without ADS (ω_h, ζ_h) and with ADS (ω_h3, ζ_h3), general.
    meter_in_paper, ads_paper : ModeClosedForm
        The same with b = C_i = 0.
    frequency_ratio, damping_ratio_ratio, decay_rate_ratio : sympy.Expr
        ω_h3/ω_h, ζ_h3/ζ_h, σ_h3/σ_h (b = C_i = 0) in m and m_a = K_a·A1.
    """

    _COEFFICIENTS = RETRACT_COEFFICIENTS

    def results(self) -> list[tuple[str, sp.Expr]]:
        """The derived relations as (label, expression) pairs, for printing.

        Returns
        -------
        list of (str, sympy.Expr)
        """
        mi, ad, mp, ap = self.meter_in, self.ads, self.meter_in_paper, self.ads_paper
        return [
            ("retract x_L/x_v2", self.transfer_meter_in["x_v2"]),
            ("retract x_L/f_L", self.transfer_meter_in["f_L"]),
            ("retract x_L/f_L with ADS on p1", self.transfer_ads["f_L"]),
            ("retract omega_h (general)", mi.omega),
            ("retract zeta_h (general)", mi.zeta),
            ("retract omega_h3 (general)", ad.omega),
            ("retract zeta_h3 (general)", ad.zeta),
            ("retract omega_h (b = C_i = 0)", mp.omega),
            ("retract zeta_h (b = C_i = 0)", mp.zeta),
            ("retract omega_h3 (b = C_i = 0)", ap.omega),
            ("retract zeta_h3 (b = C_i = 0)", ap.zeta),
            ("retract omega_h3/omega_h (m_a = K_a*A1)", self.frequency_ratio),
            ("retract zeta_h3/zeta_h (m_a = K_a*A1)", self.damping_ratio_ratio),
        ]


def _retract_equations() -> list[sp.Eq]:
    return [
        sp.Eq(Q2, K_q2 * Xv2 - K_c2 * P2),  # (5), valve 2 meters in
        sp.Eq(V_2 / beta_e * s * P2, Q2 + A_2 * s * X + C_i * (P1 - P2)),  # (20)
        sp.Eq(m * s**2 * X, A_1 * P1 - A_2 * P2 - b * s * X - F),  # (7)
    ]


@functools.cache
def derive_retract() -> RetractDerivation:
    """Derive the retracting reduced model and its modes (module docstring).

    Returns
    -------
    RetractDerivation
    """
    eqs = _retract_equations()
    tf_mi, det_mi = _solve(eqs, [X, P2, Q2], {"x_v2": Xv2, "p1": P1, "f_L": F})
    eqs_ads = eqs + [sp.Eq(P1, P1set - K_a * s**2 * X)]
    tf_ads, det_ads = _solve(eqs_ads, [X, P2, Q2, P1],
                             {"x_v2": Xv2, "p1_set": P1set, "f_L": F})
    mi, ad = _mode(det_mi), _mode_with_ads(det_ads, A_1)
    mp = _mode(det_mi.subs(PAPER_ASSUMPTIONS))
    ap = _mode_with_ads(det_ads.subs(PAPER_ASSUMPTIONS), A_1)
    to_mass = {K_a: m_a / A_1}
    return RetractDerivation(
        transfer_meter_in=tf_mi, transfer_ads=tf_ads, meter_in=mi, ads=ad,
        meter_in_paper=mp, ads_paper=ap,
        frequency_ratio=sp.simplify((ap.omega / mp.omega).subs(to_mass)),
        damping_ratio_ratio=sp.simplify((ap.zeta / mp.zeta).subs(to_mass)),
        decay_rate_ratio=sp.simplify((ap.decay_rate / mp.decay_rate).subs(to_mass)),
    )


def _monic(mode: ModeClosedForm) -> tuple[sp.Expr, sp.Expr]:
    c2, c1, c0 = mode.quadratic
    return sp.cancel(c1 / c2), sp.cancel(c0 / c2)


@functools.cache
def check_mirror() -> dict[str, bool]:
    """Do the retracting modes equal the extending ones under :data:`MIRROR`?

    Compared exactly on the monic quadratic s² + a1·s + a0 (rational functions of the
    coefficients, so ``cancel`` decides), general (b, C_i) and with ADS.

    Returns
    -------
    dict of str to bool
        ``{"meter_in": ..., "ads": ...}``.
    """
    ext, ret = derive(), derive_retract()
    out = {}
    for which in ("meter_in", "ads"):
        e = tuple(x.subs(MIRROR, simultaneous=True) for x in _monic(getattr(ext, which)))
        r = _monic(getattr(ret, which))
        out[which] = all(sp.cancel(a - c) == 0 for a, c in zip(e, r))
    return out


@dataclass(frozen=True)
class RetractForm:
    """One retracting closed form beside the paper's printed (extending) equation.

    Attributes
    ----------
    label : str
        The paper's equation number it corresponds to, e.g. "(9)".
    form : sympy.Eq
        The retracting form (b = C_i = 0; m_a = K_a·A1 in (13)–(16)).
    new : bool
        True if the paper does not print it (it prints extension only): (9), (10),
        (13), (14) with chamber 2's A2, V2, K_c2. False for (15), (16), which as read
        hold unchanged for retraction.
    holds : bool
        ``form`` is identical to the retracting derivation.
    holds_as_printed : bool
        The paper's equation as printed is (False for the new forms).
    remark : str
    """

    label: str
    form: sp.Eq
    new: bool
    holds: bool
    holds_as_printed: bool
    remark: str


_FORM_MIRROR = {A_1: A_2, V_1: V_2, K_c: K_c2}


@functools.cache
def retract_forms() -> tuple[RetractForm, ...]:
    """The retracting ω_h, ζ_h, ω_h3, ζ_h3 and their ratios, checked (class docstring).

    Returns
    -------
    tuple of RetractForm
        For the paper's eqs. (9), (10), (13), (14), (15), (16).
    """
    d = derive_retract()
    mp, ap = d.meter_in_paper, d.ads_paper
    m_pos = sp.Symbol("m_a", positive=True)
    to_mass = {K_a: m_pos / A_1, m_a: m_pos, K_a_paper: m_pos}
    derived = {"(9)": mp.omega, "(10)": mp.zeta, "(13)": ap.omega, "(14)": ap.zeta,
               "(15)": d.frequency_ratio, "(16)": d.damping_ratio_ratio}
    modes = {omega_h: mp.omega, zeta_h: mp.zeta, omega_h3: ap.omega, zeta_h3: ap.zeta}
    forms = []
    for claim in paper_claims():
        if claim.label not in derived:
            continue
        want = derived[claim.label].subs(to_mass)
        new = claim.label in ("(9)", "(10)", "(13)", "(14)")
        form = claim.reading.subs(_FORM_MIRROR, simultaneous=True) if new else claim.reading
        form = form.subs(K_a_paper, m_a)  # printed as the added mass it is
        got = _rhs(form).subs(modes).subs(to_mass)
        printed = _rhs(claim.equation).subs(modes).subs(to_mass)
        as_printed = (not new) and _identical(printed, want)
        remark = ("new: the paper's form with chamber 2's A2, V2, K_c2"
                  if new else "the paper's form as read, with m_a = K_a*A1")
        if claim.label in ("(13)", "(14)"):
            remark += " and m_a = K_a*A1"
        forms.append(RetractForm(claim.label, form, new, _identical(got, want),
                                 as_printed, remark))
    return tuple(forms)
