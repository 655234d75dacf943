"""Case "simulation": the paper's ADS experiment in closed loop, CVODES, IDAS and
compiled RK4, against scipy's BDF on the plain numpy plant."""

from __future__ import annotations

import shutil
import tempfile
import time
from pathlib import Path

import casadi as ca
import numpy as np

from smehs_sym import codegen
from smehs_sym.benchmarks import harness
from smehs_sym.benchmarks.baseline_numpy import NumpyPlant, one_sample_maps, simulate_sampled_bdf
from smehs_sym.benchmarks.horizon_profile import (
    horizon_instructions,
    horizon_sentence,
    native_horizon_of,
)
from smehs_sym.codegen.generate import casadi_source, real_header_text
from smehs_sym.codegen.spec import render_template
from smehs_sym.docstrings import fill_from
from smehs_sym.loop import simulate as sim
from smehs_sym.paper.scenarios import damping_scenario
from smehs_sym.plant.model import plant
from smehs_sym.plant.params import PAPER_RIG

SIM_MATCH_RTOL = 1e-3
"""Largest allowed |baseline − CVODES| / STATE_SCALE over the timed run, both at the
simulator's default tolerances. A sensitive closed loop amplifies integration error
(with the earlier default 1e-8, CVODES itself differed from CVODES at 1e-10 by 3e-4 in
the load step), so this is looser than the one-sample check below."""

SIM_TIGHT_MATCH_RTOL = 2e-5
"""Largest allowed |baseline − CVODES| / STATE_SCALE with both at TIGHT_FACTOR times the
default tolerances (short run through the load step): the same model, up to
integration error."""

TIGHT_FACTOR = 1e-2

SAMPLE_MAP_RTOL = 1e-5
"""Largest allowed |BDF − CVODES| / STATE_SCALE of x_(k+1) from the same x_k and u_k."""

CHAOTIC_FACTOR = 3.0
"""A closed-loop difference up to this multiple of the CVODES–IDAS difference is read as
the loop's own sensitivity (both correct), not as a different model."""

FAST = "rk4_adaptive_fast_compiled"
"""Key of the adaptive compiled loop on the plant's polynomial fast form."""
FOLDED = "rk4_adaptive_folded_compiled"
"""Key of the adaptive compiled loop with the controller's and the rig's numbers folded
in as constants (``simulate(..., fold=True)``)."""
FAST_FOLDED = "rk4_adaptive_fast_folded_compiled"
"""Key of the folded adaptive compiled loop on the polynomial fast form."""
ADAPTIVE_RUNS: dict[str, tuple[str, bool]] = {
    "rk4_adaptive_compiled": ("exact", False), FAST: ("polynomial", False),
    FOLDED: ("exact", True), FAST_FOLDED: ("polynomial", True)}
"""The adaptive compiled runs: key -> (plant form, fold)."""
ADAPTIVE_REPEATS = 9
"""Timed runs of each adaptive compiled case (each about 10 ms: the median of a few more
steadies the figure on a shared machine)."""

RK4_MATCH_RTOL = 1e-3
"""Largest allowed |RK4 − CVODES| / STATE_SCALE of x_(k+1) from the same x_k and u_k
(a fixed-step method, the simulator's default substeps per sample)."""

_DOC_REF_LOAD = """\
ref : SimulationResult
    The CVODES run of the ADS experiment (its states, commands).
load : numpy.ndarray
    Load force per sample, N."""
"""The run the profiles replay, for their docstrings (:mod:`smehs_sym.docstrings`)."""


@fill_from({"ref_load": _DOC_REF_LOAD})
def profile_cvodes_samples(ref, load: np.ndarray, ts: float, baseline_per_step: float
                           ) -> str:
    """Where the CVODES mode's time goes: the simulator's own CVODES integrator (the
    one inside ``plant_step_function``) on every sample of the run, with its statistics.

    Parameters
    ----------
    {{ref_load}}
    ts : float
        Sample time, s.
    baseline_per_step : float
        Wall time per BDF step of the scipy baseline, s.

    Returns
    -------
    str
        The profile note: wall time per sample (us), steps, RHS and Jacobian
        evaluations, setups and failed steps per sample, cost per step against the
        baseline's.
    """
    outer = sim.plant_step_function("cvodes", ts)
    integ = next(outer.instruction_MX(k).which_function() for k in
                 range(outer.n_instructions()) if outer.instruction_id(k) == ca.OP_CALL)
    pv = PAPER_RIG.to_vector()
    keys = ("nsteps", "nfevals", "n_call_jacF", "nlinsetups", "netfails", "nncfails")
    tot = dict.fromkeys(keys, 0.0)
    first_steps = []
    n = len(load)
    t0 = time.perf_counter()
    for k in range(n):
        u = np.array([ref.commands[k, 0], ref.commands[k, 1], load[k], 0, 0, 0])
        integ(x0=ref.states[k] / sim.STATE_SCALE, p=np.concatenate([u, pv]))
        st = integ.stats()
        for key in keys:
            tot[key] += float(st.get(key, 0))
        first_steps.append(float(st.get("hinused", np.nan)))
    wall = (time.perf_counter() - t0) / n
    per = {k: v / n for k, v in tot.items()}
    per_step = wall / max(per["nsteps"], 1e-12)
    return (f"profile of the CVODES mode (the simulator's integrator called on each of "
            f"the {n} samples): {wall * 1e6:.0f} us per sample; per sample "
            f"{per['nsteps']:.1f} steps, {per['nfevals']:.1f} RHS, {per['n_call_jacF']:.1f} "
            f"Jacobian evaluations, {per['nlinsetups']:.1f} linear-solver setups, "
            f"{per['netfails'] + per['nncfails']:.2f} failed steps; i.e. "
            f"{per_step * 1e6:.1f} us per step. Both sides restart "
            f"their integrator at every sample (the held command jumps): CVODES from order "
            f"1 with a first step of median {np.nanmedian(first_steps):.2g} s, scipy's BDF "
            f"likewise, so both take a similar number of steps per sample and the "
            f"speed-up is the ratio of the cost per step, {per_step * 1e6:.1f} us (CVODES) "
            f"against {baseline_per_step * 1e6:.0f} us (scipy BDF in Python)")


def rhs_instructions(states: np.ndarray, inputs: np.ndarray, work: Path,
                     form: str = "exact") -> float:
    """Instructions per evaluation of the plant RHS (C of ``plant().ode`` as the code
    generator writes it, built like the generated controller) over the given states and
    inputs, by callgrind (:func:`smehs_sym.codegen.instructions_per_call`).

    Parameters
    ----------
    states : numpy.ndarray
        Plant states to evaluate at, (N, 8), SI units.
    inputs : numpy.ndarray
        Inputs at those states, (N, 6).
    work : Path
        Build folder (created if missing).
    form : {"exact", "polynomial"}
        The plant's smooth limits (:func:`smehs_sym.plant.model.plant`).

    Returns
    -------
    float
        Instructions per RHS evaluation (mean over up to 2000 states).

    Raises
    ------
    NotAvailableError
        If valgrind or gcc is missing, or the RHS needs larger work arrays than
        the driver has.
    """
    if shutil.which("valgrind") is None or shutil.which("gcc") is None:
        raise harness.NotAvailableError("valgrind or gcc missing")
    ode = plant(form).ode
    if ode.sz_iw() > 64 or ode.sz_w() > 1024:
        raise harness.NotAvailableError("work arrays of the RHS larger than the driver's")
    xs, us, ps = (ca.SX.sym(n, ode.size1_in(k)) for k, n in enumerate(("x", "u", "p")))
    fun = ca.Function("plant_rhs", [xs, us, ps], [ode(xs, us, ps)])
    work.mkdir(parents=True, exist_ok=True)
    (work / "plant_rhs_real.h").write_text(real_header_text("plant_rhs", "double"),
                                           encoding="utf-8")
    casadi_source([fun], "plant_rhs", "double", "plant_rhs_real.h", work)

    def table(name: str, a: np.ndarray) -> str:
        rows = ",\n".join("{" + ", ".join(float(v).hex() for v in row) + "}" for row in a)
        return f"static const casadi_real {name}[{a.shape[0]}][{a.shape[1]}] = {{\n{rows}}};\n"

    pv = PAPER_RIG.to_vector()
    (work / "plant_states.h").write_text(
        f"#define N_REC {states.shape[0]}\n" + table("rec_x", states) + table("rec_u", inputs)
        + "static const casadi_real rec_p[" + str(pv.size) + "] = {"
        + ", ".join(float(v).hex() for v in pv) + "};\n", encoding="utf-8")
    (work / "rhs_driver.c").write_text(render_template(
        "plant_rhs_driver.c", package="smehs_sym.benchmarks", folder="drivers"),
        encoding="utf-8")
    exe = work / "rhs_driver"
    codegen.run_tool([codegen.HOST.cc, *codegen.HOST_WARNING_FLAGS, codegen.OPTIMISATION,
                      "-I", str(work), str(work / "rhs_driver.c"), str(work / "plant_rhs.c"),
                      "-o", str(exe), "-lm"])
    n = min(states.shape[0], 2000)
    return codegen.instructions_per_call(lambda m: [str(exe), str(m)], n, work)


@fill_from({"ref_load": _DOC_REF_LOAD})
def profile_compiled_rk4(ref, load: np.ndarray, kernel_per_sample: float) -> str:
    """Where the compiled RK4 mode's time goes, in deterministic instruction counts: the
    plant RHS (callgrind of its CasADi C over the run's states) times the RK4
    evaluations per sample; the controller step is counted in the step case.

    Parameters
    ----------
    {{ref_load}}
    kernel_per_sample : float
        Wall time of the compiled horizon call per sample, s.

    Returns
    -------
    str
        The profile note (instructions per RHS and per sample).
    """
    n = len(load)
    inputs = np.column_stack([ref.commands, load, np.zeros((n, 3))])
    evals = 4 * sim.DEFAULT_SUBSTEPS
    work = Path(tempfile.mkdtemp(prefix="smehs_bench_rhs_"))
    try:
        ipr = rhs_instructions(ref.states[:-1], inputs, work)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    harness._PROFILE.update(rhs_instructions=ipr, rk4_evaluations=evals,
                    kernel_per_sample=kernel_per_sample)
    return (f"profile of the compiled RK4 mode: one plant RHS evaluation is {ipr:,.0f} "
            f"instructions (callgrind of its generated C, {codegen.OPTIMISATION}, over the run's "
            f"states); a "
            f"sample needs {evals} of them ({sim.DEFAULT_SUBSTEPS} RK4 substeps), "
            f"{evals * ipr:,.0f} instructions, plus one controller step (see the "
            f"controller-step notes); the compiled horizon call took "
            f"{kernel_per_sample * 1e6:.1f} us per sample here")


def adaptive_levels(ref, load: np.ndarray, ts: float) -> str:
    """How many samples of the CVODES run the adaptive step takes at each level (its
    step from every CVODES sample), and the plant RHS evaluations per sample.

    Parameters
    ----------
    ref : SimulationResult
        The CVODES run.
    load : np.ndarray
        Its held load per sample, N.
    ts : float
        Sample time, s.

    Returns
    -------
    str
        The sentence for the notes.
    """
    n = len(load)
    inputs = np.column_stack([ref.commands, load, np.zeros((n, 3))])
    step = sim.rk4_adaptive_step_function(ts).map(n)
    _, levels, evaluations = step(ref.states[:-1].T, inputs.T, PAPER_RIG.to_vector())
    levels = np.array(levels).ravel()
    counts = {int(v): int(np.sum(levels == v)) for v in sim.ADAPTIVE_LEVELS}
    evals = float(np.mean(np.array(evaluations)))
    harness._PROFILE.update(adaptive_evaluations=float(evals))
    return (f"adaptive RK4 on the CVODES run's samples: {counts} samples at "
            f"{'/'.join(map(str, sim.ADAPTIVE_LEVELS))} "
            f"substeps, {evals:.2f} RHS evaluations per sample on average (RK4-16: "
            f"{4 * sim.DEFAULT_SUBSTEPS})")


def adaptive_profile(kernel_per_sample: float, levels: str) -> str:
    """Where a sample of the adaptive loop goes: the plant RHS evaluations and the
    controller step, in instructions where the profiles measured them.

    Parameters
    ----------
    kernel_per_sample : float
        Measured time of the horizon call per sample, s.
    levels : str
        The sentence of :func:`adaptive_levels`.

    Returns
    -------
    str
        The sentence for the notes.
    """
    evals = harness._PROFILE.get("adaptive_evaluations")
    ipr = harness._PROFILE.get("rhs_instructions")
    ctrl = harness._PROFILE.get("controller_instructions")
    harness._PROFILE.update(adaptive_kernel_per_sample=kernel_per_sample)
    parts = [f"{kernel_per_sample * 1e6:.2f} us per sample here (500x real time at "
             "Ts = 1 ms needs 2 us per sample, controller included)"]
    if evals is not None and ipr is not None:
        parts.append(f"plant: {evals:.2f} RHS evaluations x {ipr:,.0f} instructions = "
                     f"{evals * ipr:,.0f} instructions per sample")
    if ctrl is not None:
        parts.append(f"controller step: {ctrl:,.0f} instructions (callgrind, see "
                     "step.instructions.double)")
    else:
        parts.append("controller step instructions: see step.instructions.double")
    return "; ".join(parts) + "; " + levels


def _rms(v: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(v))))


@fill_from({"case_parameters": harness.CASE_PARAMETERS_DOC})
def case_simulation(settings: harness.Settings, report: harness.Report) -> None:
    """Closed-loop ADS experiment: CVODES, IDAS, compiled RK4 against scipy BDF.

    {{case_parameters}}
    """
    controller = harness.ads_controller()
    scenario = harness.ads_scenario(settings)
    ts = controller.sample_time
    horizon = scenario.duration
    n = scenario.sample_count(ts)
    work = (f"{horizon:g} s simulated, Ts = {ts * 1e3:g} ms, {n} samples"
            + (" (QUICK: shortened run, load step at "
               f"{scenario.load_force.times[1]:g} s)" if settings.quick else ""))

    # the folded runs compile once per parameter set (two libraries): full runs only
    adaptive = {k: v for k, v in ADAPTIVE_RUNS.items() if settings.extras or not v[1]}

    def run(solver: str, compiled: bool = False, plant_form: str = "exact",
            fold: bool = False):
        return sim.simulate(controller, scenario, PAPER_RIG, solver=solver,
                            compiled=compiled, plant_form=plant_form, fold=fold)

    first = {}
    t0 = time.perf_counter()
    first["cvodes"] = run("cvodes")
    first_cvodes_wall = time.perf_counter() - t0
    t0 = time.perf_counter()
    first["rk4_compiled"] = run("rk4", compiled=True)
    first_rk4_wall = time.perf_counter() - t0
    first["idas"] = run("idas")
    first["rk4"] = run("rk4")
    t0 = time.perf_counter()
    first["cvodes_compiled"] = run("cvodes", compiled=True)
    first_cvodes_compiled_wall = time.perf_counter() - t0
    first["idas_compiled"] = run("idas", compiled=True)
    t0 = time.perf_counter()
    first["rk4_adaptive_compiled"] = run("rk4_adaptive", compiled=True)
    first_adaptive_wall = time.perf_counter() - t0
    first[FAST] = run("rk4_adaptive", compiled=True, plant_form="polynomial")
    for key in (k for k in (FOLDED, FAST_FOLDED) if k in adaptive):
        form, fold = adaptive[key]
        first[key] = run("rk4_adaptive", compiled=True, plant_form=form, fold=fold)

    # --- the baseline, checked against CVODES before timing ---------------------
    time_grid, refs_k, load = scenario.sample(ts, controller.reference_names)
    ic = sim.initial_condition(controller, scenario, PAPER_RIG, refs_k[0], float(load[0]))
    npl = NumpyPlant(PAPER_RIG)
    pc = controller.parameters
    step = controller.step

    def controller_step(xc, y, r):
        u, xc_next, _ = step(xc, y, r, pc)
        return np.array(u).ravel(), np.array(xc_next).ravel()

    atol = sim.DEFAULT_ATOL * sim.STATE_SCALE

    def baseline():
        return simulate_sampled_bdf(npl, controller_step, ic.controller_state, ic.state,
                                    refs_k, load, ts, rtol=sim.DEFAULT_RTOL, atol=atol,
                                    analytic_jacobian=True)

    t0 = time.perf_counter()
    base_run = baseline()
    base_first = time.perf_counter() - t0  # the checked run is also the first timed one
    ref = first["cvodes"]
    # 1. Same model, same sampling and hold: replay every CVODES sample (x_k, u_k, f_L)
    #    through the baseline's BDF, one sample at a time (no feedback to amplify).
    replay = one_sample_maps(npl, ref.states, ref.commands, load, ts,
                             rtol=sim.DEFAULT_RTOL, atol=atol)
    e_map = harness.check_close("scipy BDF one-sample maps vs CVODES", replay, ref.states[1:],
                        sim.STATE_SCALE, SAMPLE_MAP_RTOL)
    report.notes.append(
        f"simulation: replaying all {n} CVODES samples (x_k, u_k, f_L held) through the "
        f"baseline's BDF gives the same x_(k+1) to {e_map:.2g} (max |diff| / state scale "
        f"({', '.join(f'{v:g}' for v in sim.STATE_SCALE)}); tolerance {SAMPLE_MAP_RTOL:g})")
    # 2. The closed-loop trajectories themselves.
    err = float(np.max(np.abs(base_run.states - ref.states) / sim.STATE_SCALE))
    spread_toolkit = float(np.max(np.abs(first["idas"].states - ref.states)
                                  / sim.STATE_SCALE))
    if err <= SIM_MATCH_RTOL:
        report.notes.append(
            f"simulation: the closed-loop baseline trajectory matches CVODES to {err:.2g} "
            f"(scaled; tolerance {SIM_MATCH_RTOL:g}) at rtol = {sim.DEFAULT_RTOL:g}, atol = "
            f"{sim.DEFAULT_ATOL:g} (scaled); BDF took {base_run.steps} steps, "
            f"{base_run.rhs_evaluations} RHS and {base_run.jacobian_evaluations} Jacobian "
            "evaluations")
    elif spread_toolkit > SIM_MATCH_RTOL and err <= CHAOTIC_FACTOR * spread_toolkit:
        report.notes.append(
            f"simulation: WARNING the closed loop is not reproducible over this run: the "
            f"toolkit's own CVODES and IDAS runs differ by {spread_toolkit:.2g} (scaled), "
            f"and the baseline differs from CVODES by {err:.2g}, of the same order. The "
            "controller drives the loop into a sensitive (limit-cycle) regime where any "
            "two correct integrations part; the same-answer check rests on the "
            "one-sample replay above. Work is comparable: BDF took "
            f"{base_run.steps} steps, {base_run.rhs_evaluations} RHS and "
            f"{base_run.jacobian_evaluations} Jacobian evaluations; RMS position error "
            f"{_rms(base_run.states[:, 0] - ref.references[:, 0]) * 1e3:.2f} mm (baseline) "
            f"vs {_rms(ref.position_error) * 1e3:.2f} mm (CVODES)")
    else:
        raise harness.BaselineMismatchError(
            f"scipy BDF closed loop vs CVODES: differ by {err:.3g} (scaled), tolerance "
            f"{SIM_MATCH_RTOL:g} (CVODES vs IDAS: {spread_toolkit:.3g})")
    # Second route: at tight tolerances the two integrations must converge onto each
    # other, which shows that they integrate the same model (short run through the step).

    short_horizon = 0.04 if settings.quick else 0.15
    short = damping_scenario(duration=short_horizon, hold=0.01, step_time=short_horizon / 2)
    _, refs_s, load_s = short.sample(ts, controller.reference_names)
    ic_s = sim.initial_condition(controller, short, PAPER_RIG, refs_s[0], float(load_s[0]))
    tight_tol = TIGHT_FACTOR * sim.DEFAULT_RTOL
    tight = sim.simulate(controller, short, PAPER_RIG, solver="cvodes",
                         rtol=tight_tol, atol=TIGHT_FACTOR * sim.DEFAULT_ATOL)
    tight_base = simulate_sampled_bdf(
        npl, controller_step, ic_s.controller_state, ic_s.state, refs_s, load_s, ts,
        rtol=tight_tol, atol=TIGHT_FACTOR * sim.DEFAULT_ATOL * sim.STATE_SCALE)
    e_tight = harness.check_close("scipy BDF vs CVODES at tight tolerances", tight_base.states,
                          tight.states, sim.STATE_SCALE, SIM_TIGHT_MATCH_RTOL)
    report.notes.append(
        f"simulation: at rtol = {tight_tol:g} the two agree to {e_tight:.2g} "
        f"(tolerance {SIM_TIGHT_MATCH_RTOL:g}; {short.duration:g} s run through the load "
        "step): the difference above is integration error, not a different model")
    # 3. The fixed-step mode against CVODES, sample by sample (its truncation error).
    inputs = np.column_stack([ref.commands, load, np.zeros((n, 3))])
    rk4_map = sim.plant_step_function("rk4", ts, substeps=sim.DEFAULT_SUBSTEPS).map(n)
    x_rk4 = np.array(rk4_map(ref.states[:-1].T, inputs.T, PAPER_RIG.to_vector())).T
    e_rk4 = harness.check_close("RK4 one-sample maps vs CVODES", x_rk4, ref.states[1:],
                        sim.STATE_SCALE, RK4_MATCH_RTOL)
    report.notes.append(
        f"simulation: the fixed-step RK4 ({sim.DEFAULT_SUBSTEPS} substeps) plant step "
        f"from every CVODES sample matches CVODES's x_(k+1) to {e_rk4:.2g} (scaled; "
        f"tolerance {RK4_MATCH_RTOL:g})")
    for key, what in (("rk4_adaptive_compiled", "compiled adaptive RK4 closed loop"),
                      (FAST, "compiled adaptive RK4 closed loop on the plant's polynomial "
                             "fast form"),
                      (FOLDED, "compiled adaptive RK4 closed loop, parameters folded in"),
                      (FAST_FOLDED, "compiled adaptive RK4 closed loop on the polynomial "
                                    "fast form, parameters folded in")):
        if key not in adaptive:
            continue
        fast = first[key]
        e_xl = float(np.max(np.abs(fast.signal("x_L") - ref.signal("x_L"))))
        e_sc = float(np.max(np.abs(fast.states - ref.states) / sim.STATE_SCALE))
        report.figures.append(harness.Figure(
            key=f"sim.{key}.accuracy",
            title=f"{what} against CVODES (on the model) over the run, load drop "
                  "included: max |x - x_ref| / STATE_SCALE over samples and states (not "
                  f"divided by the largest state); max |x_L - x_L,ref| = {e_xl * 1e3:.3g} "
                  "mm (target 0.1 mm)", unit="1", value=max(e_sc, 1e-300),
            target="<= 1e-3 scaled and x_L within 0.1 mm",
            met=bool(e_sc <= 1e-3 and e_xl <= 1e-4)))
    levels = adaptive_levels(ref, load, ts)
    report.notes.append("simulation: " + levels)
    for name in ("cvodes_compiled", "idas_compiled", "idas", "rk4", "rk4_compiled",
                 *adaptive):
        e = float(np.max(np.abs(first[name].states - ref.states) / sim.STATE_SCALE))
        report.notes.append(f"simulation: closed-loop {name} run differs from CVODES by "
                            f"{e:.2g} (scaled) over the run")

    for key in (k for k in (FOLDED, FAST_FOLDED) if k in adaptive):
        plain = "rk4_adaptive_compiled" if key == FOLDED else FAST
        e = float(np.max(np.abs(first[key].states - first[plain].states) / sim.STATE_SCALE))
        report.notes.append(f"simulation: folding the parameters in ({key} against {plain}) "
                            f"changes the run by {e:.2g} (scaled, max over the run)")

    # --- timing -----------------------------------------------------------------
    timings = {
        "cvodes": harness.time_repeated(lambda: run("cvodes"), settings.sim_repeats, warmup=0),
        "idas": harness.time_repeated(lambda: run("idas"), settings.sim_repeats, warmup=0),
        "cvodes_compiled": harness.time_repeated(lambda: run("cvodes", compiled=True),
                                         settings.sim_repeats, warmup=0),
        "idas_compiled": harness.time_repeated(lambda: run("idas", compiled=True),
                                       settings.sim_repeats, warmup=0),
        "rk4": harness.time_repeated(lambda: run("rk4"), settings.sim_repeats, warmup=0),
        "rk4_compiled": harness.time_repeated(lambda: run("rk4", compiled=True),
                                      max(settings.sim_repeats, 3), warmup=0),
        "rk4_adaptive_compiled": harness.time_repeated(
            lambda: run("rk4_adaptive", compiled=True),
            max(settings.sim_repeats, ADAPTIVE_REPEATS), warmup=0),
        **{key: harness.time_repeated(
            lambda form=form, fold=fold: run("rk4_adaptive", compiled=True,
                                             plant_form=form, fold=fold),
            max(settings.sim_repeats, ADAPTIVE_REPEATS), warmup=0)
           for key, (form, fold) in adaptive.items() if key != "rk4_adaptive_compiled"},
    }
    kernels = {key: float(np.median([
        run("rk4_adaptive", compiled=True, plant_form=form, fold=fold).timing.run
        for _ in range(max(settings.sim_repeats, ADAPTIVE_REPEATS))]))
        for key, (form, fold) in adaptive.items() if fold}
    runs_f = [run("rk4_adaptive", compiled=True, plant_form="polynomial").timing.run
              for _ in range(max(settings.sim_repeats, ADAPTIVE_REPEATS))]
    kernel_f = float(np.median(runs_f))
    runs_a = [run("rk4_adaptive", compiled=True).timing.run
              for _ in range(max(settings.sim_repeats, ADAPTIVE_REPEATS))]
    kernel_a = float(np.median(runs_a))
    # (the horizon-call times above are taken before the callgrind runs below)
    instructions = {}
    for form, fold in ((("polynomial", False), ("exact", False), ("polynomial", True),
                        ("exact", True)) if settings.extras else ()):
        label = form + (", folded" if fold else "")
        try:
            instructions[label] = horizon_instructions(native_horizon_of(
                "rk4_adaptive", form, folded=fold))
        except harness.NotAvailableError as exc:
            report.notes.append(f"simulation: instructions per sample ({label}) not "
                                f"available: {exc}")
    report.notes.append(
        f"simulation: of the compiled adaptive RK4 simulate() call "
        f"({timings['rk4_adaptive_compiled'].median * 1e3:.3g} ms median), the compiled "
        f"horizon call itself takes {kernel_a * 1e3:.3g} ms ({horizon / kernel_a:.0f}x "
        f"real time, {kernel_a / n * 1e6:.2f} us per sample); the rest is the per-call "
        "set-up in Python")
    runs_k = [run("rk4", compiled=True).timing.run for _ in range(max(settings.sim_repeats, 3))]
    whole = timings["rk4_compiled"].median
    kernel = float(np.median(runs_k)) / n
    report.notes.append(
        f"simulation: of the compiled RK4 simulate() call ({whole * 1e3:.3g} ms median), "
        f"the compiled horizon call itself takes {np.median(runs_k) * 1e3:.3g} ms "
        f"({horizon / np.median(runs_k):.0f}x real time); the rest is the per-call set-up "
        "in Python (scenario validation, the operating point, the controller's "
        f"spectral-radius check with 2 x {len(controller.state_names)} step calls, result "
        "arrays)")
    more = settings.baseline_sim_repeats - 1
    base = harness.Timing((base_first,) + (harness.time_repeated(baseline, more, warmup=0).samples
                                   if more > 0 else ()))
    base_per_step = base.median / max(base_run.steps, 1)
    for profile in ((lambda: profile_cvodes_samples(ref, load, ts, base_per_step),
                     lambda: profile_compiled_rk4(ref, load, kernel))
                    if settings.extras else ()):
        try:
            report.notes.append("simulation: " + profile())
        except Exception as exc:  # noqa: BLE001 - a profile is optional information
            report.notes.append(f"simulation: profile not available: {exc}")
    bname = ("scipy solve_ivp(BDF) per 1 ms sample on a hand numpy transcription of the "
             "plant with its analytic Jacobian (CVODES gets CasADi's exact Jacobian too), "
             "rtol/atol as CVODES; controller step evaluated through the same CasADi "
             "Function in both paths")
    titles = {
        "cvodes": "ADS experiment, CVODES sampled-data mode (simulate(solver='cvodes'))",
        "idas": "ADS experiment, IDAS, DAE form (simulate(solver='idas'))",
        "cvodes_compiled": "ADS experiment, CVODES sampled-data mode with the controller "
                           "step and the DAE Functions compiled by gcc "
                           "(compiler_flags.SIMULATOR_FLAGS) "
                           "(simulate(solver='cvodes', compiled=True))",
        "idas_compiled": "ADS experiment, IDAS, controller and DAE Functions compiled "
                         "(simulate(solver='idas', compiled=True))",
        "rk4": f"ADS experiment, fixed-step RK4 ({sim.DEFAULT_SUBSTEPS} substeps), CasADi "
               "VM, not compiled",
        "rk4_compiled": f"ADS experiment, fixed-step RK4 ({sim.DEFAULT_SUBSTEPS} substeps), "
                        "compiled with gcc (compiler_flags.SIMULATOR_FLAGS)",
        "rk4_adaptive_compiled": f"ADS experiment, RK4 with "
                                 f"{'/'.join(map(str, sim.ADAPTIVE_LEVELS))} substeps "
                                 "chosen by the state (simulate(solver='rk4_adaptive', "
                                 "compiled=True))",
        FAST: "ADS experiment, the adaptive compiled loop on the plant's polynomial fast "
              "form (simulate(solver='rk4_adaptive', compiled=True, "
              "plant_form='polynomial'))",
        FOLDED: "ADS experiment, the adaptive compiled loop with the controller's and the "
                "rig's numbers folded in (simulate(solver='rk4_adaptive', compiled=True, "
                "fold=True))",
        FAST_FOLDED: "ADS experiment, the folded adaptive compiled loop on the polynomial "
                     "fast form (simulate(solver='rk4_adaptive', compiled=True, "
                     "plant_form='polynomial', fold=True))",
    }
    # Target (a) is the CVODES sampled-data mode's, shown for both of its forms.
    targets = {"cvodes": 50.0, "cvodes_compiled": 50.0, "idas": None, "idas_compiled": None,
               "rk4": None, "rk4_compiled": 1000.0, "rk4_adaptive_compiled": None,
               FAST: None, FOLDED: None, FAST_FOLDED: None}
    keys = ("cvodes", "cvodes_compiled", "idas", "idas_compiled", "rk4", "rk4_compiled",
            *adaptive)
    for key in keys:
        report.figures.append(harness.speedup_figure(
            f"sim.{key}", f"{titles[key]}; {work}", timings[key], base, bname,
            targets[key]))
    for key in keys:
        rt = horizon / timings[key].median
        # issue 13: the compiled fixed-step closed loop >= 500x real time on one core
        target = 500.0 if key in adaptive else None
        report.figures.append(harness.Figure(
            key=f"sim.{key}.realtime", title=f"simulated seconds per wall second, {key}",
            unit="x real time", value=rt,
            target="" if target is None else f">= {target:g}x real time",
            met=None if target is None else bool(rt >= target)))
    report.figures.append(harness.Figure(
        key="sim.baseline.realtime", title="simulated seconds per wall second, scipy BDF",
        unit="x real time", value=horizon / base.median))
    report.figures.append(harness.Figure(
        key="sim.rk4_adaptive_compiled.kernel_realtime",
        title="simulated seconds per wall second of the compiled adaptive horizon call "
              "alone (controller and plant in C, without simulate()'s set-up in Python)",
        unit="x real time", value=horizon / kernel_a))
    report.figures.append(harness.Figure(
        key=f"sim.{FAST}.kernel_realtime",
        title="simulated seconds per wall second of the compiled adaptive horizon call "
              "alone on the plant's polynomial fast form", unit="x real time",
        value=horizon / kernel_f))
    for key, kernel_k in kernels.items():
        report.figures.append(harness.Figure(
            key=f"sim.{key}.kernel_realtime",
            title=f"simulated seconds per wall second of the horizon call alone, {key}",
            unit="x real time", value=horizon / kernel_k))
    rt_a = max(horizon / timings[key].median for key in adaptive)
    if rt_a < 500.0:
        report.notes.append("simulation: why the adaptive RK4 loop misses 500x real time: "
                            + adaptive_profile(kernel_a / n, levels)
                            + horizon_sentence(instructions))
    elif instructions:  # the deterministic counts behind the wall times, met or not
        report.notes.append("simulation: " + horizon_sentence(instructions).removeprefix("; "))
    for mode, label, wall in (("rk4_adaptive_compiled", "adaptive compiled",
                               first_adaptive_wall),
                              ("rk4_compiled", "compiled", first_rk4_wall)):
        tim = first[mode].timing
        report.figures.append(harness.Figure(
            key=f"sim.{mode}.compile",
            title=f"one-off cost of the {label} mode: gcc (SIMULATOR_FLAGS) of the generated "
                  f"horizon C (build of the CasADi graph {tim.build:.2f} s, first call in all "
                  f"{wall:.2f} s; cached afterwards)", unit="s", value=tim.compile))
    report.figures.append(harness.Figure(
        key="sim.cvodes.build", title="one-off cost of the CVODES mode: building the "
        f"Functions (first call in all {first_cvodes_wall:.2f} s)", unit="s",
        value=first["cvodes"].timing.build))
    tim = first["cvodes_compiled"].timing
    report.figures.append(harness.Figure(
        key="sim.cvodes_compiled.compile",
        title="one-off cost of the compiled CVODES mode: gcc of the controller step "
              "(cached on disk) and jit of the integrator's DAE Functions (first call "
              f"in all {first_cvodes_compiled_wall:.2f} s)",
        unit="s", value=tim.compile))
