"""The report's summary of key findings, its order of sections, wide tables and the
fast-mode labels (smehs_sym/presentation/findings.py, document.py, build.py), on small
documents and stand-in study data (the whole report: tests/test_report.py)."""

from __future__ import annotations

import csv
import math
import re
from types import SimpleNamespace

import numpy as np

from smehs_sym.plant.params import PAPER_RIG
from smehs_sym.presentation import build, document, findings
from smehs_sym.presentation.table import Table


def _sections() -> list[document.Section]:
    wide = Table("wide", "Twenty columns", tuple(f"c{k} [m]" for k in range(20)),
                 ((math.pi * 1e5, *(1.0 / 3.0 for _ in range(19))),))
    return [
        document.Section("Energy", "energy", [
            document.Text("Energy body."),
            document.Finding("energy", "Energy finding 1.5 kJ.", "pareto")]),
        document.Section("Damping", "damping", [
            document.Finding("damping", "Damping finding omega 123 rad/s.", "locus"),
            document.Finding("unknown topic", "Last finding."),
            wide]),
    ]


def test_the_summary_opens_the_page_in_topic_order_with_links(tmp_path) -> None:
    document.write_report(_sections(), ["Head line."], tmp_path, order=findings.TOPICS)
    page = (tmp_path / "index.html").read_text(encoding="utf-8")
    md = (tmp_path / "index.md").read_text(encoding="utf-8")
    summary = page[page.index('id="summary"'):page.index("</section>")]
    # before the contents and every section; damping before energy (TOPICS), others last
    assert page.index('id="summary"') < page.index("<h2>Contents</h2>") < page.index(
        '<h2 id="energy">')
    items = re.findall(r"<li>(.*?)</li>", summary)
    assert [i.split(" ")[0] for i in items] == ["Damping", "Energy", "Last"]
    assert '<a href="#damping">section 2</a>, <a href="#fig-locus">figure</a>' in items[0]
    assert '<a href="#energy">section 1</a>' in items[1] and "fig-" not in items[2]
    # a finding is listed once, in the summary, not again in its section
    assert page.count("Damping finding omega 123 rad/s.") == 1
    assert md.index("## Key findings") < md.index("## Contents")
    assert "- Damping finding omega 123 rad/s. ([section 2](#damping), [figure](#fig-locus))" \
        in md


def test_a_wide_table_scrolls_and_is_rounded_but_its_csv_is_not(tmp_path) -> None:
    document.write_report(_sections(), [], tmp_path)
    page = (tmp_path / "index.html").read_text(encoding="utf-8")
    assert '<div class="table-scroll"><table id="table-wide" class="wide">' in page
    assert ".table-scroll{max-width:100%;overflow-x:auto" in page
    assert "<td>314200</td>" in page and "<td>0.3333</td>" in page
    assert "significant digits, the CSV has them all" in page
    rows = list(csv.reader(
        (tmp_path / "tables" / "wide.csv").read_text(encoding="utf-8").splitlines()))
    assert float(rows[1][0]) == math.pi * 1e5 and float(rows[1][1]) == 1.0 / 3.0


def test_no_finding_says_so(tmp_path) -> None:
    document.write_report([document.Section("A", "a", [document.Text("x")])], [], tmp_path)
    assert "No study of this report gave a key finding." in (
        tmp_path / "index.html").read_text(encoding="utf-8")


# Stand-ins of the studies: only the attributes the sentences read.
def stub(**attributes) -> SimpleNamespace:
    return SimpleNamespace(**attributes)


def _row(ka, m_a, omega, zeta):
    return stub(ka=ka, added_mass=m_a, omega_dae=omega, zeta_dae=zeta, decay_dae=zeta * omega)


def test_the_damping_sentence_is_made_of_the_numbers() -> None:
    study = stub(rows=(_row(0.0, 0.0, 300.0, 0.2), _row(5e4, 100.0, 250.0, 0.22)))
    s = findings.damping_finding(study)
    assert "omega_h = 300 to 250 rad/s" in s and "zeta_h from 0.2 to 0.22" in s
    # decay 60 -> 55 1/s: slower, so an added mass
    assert "from 60 to 55 1/s (-8.3 %)" in s and "not as added damping" in s
    faster = stub(rows=(_row(0.0, 0.0, 300.0, 0.2), _row(5e4, 100.0, 290.0, 0.3)))
    assert "die out faster" in findings.damping_finding(faster)
    assert findings.damping_finding(stub(rows=(_row(0.0, 0.0, 1.0, 0.1),))) is None


def _outcome(overshoot_m, swing_m=None):
    return stub(metrics=None if overshoot_m is None else stub(max_overshoot=overshoot_m),
              plant_alone=None if swing_m is None else stub(first_swing=swing_m))


def _controller(name, label, with_ads, without, swing=0.02, track=1e-3):
    return stub(name=name, label=label, with_ads=_outcome(with_ads, swing),
              without_ads=_outcome(without, swing), tracking=stub(metrics=stub(
                  max_abs_error=track)))


def test_the_load_drop_and_tracking_sentences_are_made_of_the_numbers() -> None:
    data = stub(controllers=(_controller("bstdndo", "BSTDNDO", 0.0121, 0.0149),
                           _controller("smc", "SMC", 0.013, 0.016, track=3e-3),
                           _controller("cascade", "cascade", None, 0.0171, track=2e-3)),
              rows=(stub(metric="max tracking error", unit="mm", proposed_label="BSTDNDO",
                       baseline_label="SMC", ours_proposed=1.0, ours_baseline=3.0,
                       ours_change_percent=-66.7, paper_proposed=2.35,
                       paper_baseline=3.62, paper_change_percent=-35.0),))
    s = findings.load_drop_finding(data)
    assert "BSTDNDO 12.1 mm with ADS and 14.9 mm without" in s
    assert "the cascade n/a mm with ADS and 17.1 mm without" in s
    assert "plant alone (valves frozen) 20 mm" in s and "failed or did not settle: cascade" in s
    assert "(the paper: 13.6 mm with ADS, 15.2 mm without" in s
    t = findings.tracking_finding(data)
    assert "BSTDNDO 1 mm against SMC 3 mm (-67 %; the paper: 2.35 against 3.62 mm" in t
    assert t.endswith("; cascade 2 mm.")


def test_the_energy_sentence_compares_no_ads_with_the_largest_gain() -> None:
    pts = [stub(controller="BSTDNDO", scenario="damping", p2_set=2.5e6, ads_gain=ka,
              added_mass=m, supply_energy=e, oscillation_duration=d, failure="")
           for ka, m, e, d in ((5e4, 100.0, 1100.0, 0.1), (0.0, 0.0, 1000.0, 0.2))]
    s = findings.energy_finding(stub(points=tuple(pts)))
    assert "from K_a = 0 to m_a = 100 kg" in s and "from 1 to 1.1 kJ (+10 %)" in s
    assert "duration from 0.2 to 0.1 s" in s
    assert findings.energy_finding(stub(points=tuple(pts[:1]))) is None


def test_the_monte_carlo_sentence_says_where_no_rig_gave_a_number(monkeypatch) -> None:
    rows = [["max tracking error: BSTDNDO < SMC", "", "", "", "95%", 40],
            ["max overshoot: with ADS < without (BSTDNDO)", "", "", "", "nan", 0]]
    monkeypatch.setattr(findings, "claim_rows", lambda study, nominal: rows)
    failed = {"bstdndo": [(0, "bstdndo", "tracking", "unstable: ...")] * 7, "smc": []}
    study = stub(settings=stub(runs=4, controllers=("bstdndo", "smc")),
                 rows=[{"controller": c} for c in ("bstdndo", "smc") for _ in range(4)],
                 failures=lambda name: failed[name])
    n = 4 * len(findings.VARIANTS)
    assert findings.monte_carlo_finding(study) == (
        "Monte-Carlo over 4 uncertain rigs with the rig effects: max tracking "
        "error: BSTDNDO < SMC holds on 95% of 40 rigs; no rig gave both numbers "
        "for max overshoot: with ADS < without (BSTDNDO); runs that gave a number: "
        f"BSTDNDO {n - 7} of {n}, SMC {n} of {n}.")
    monkeypatch.setattr(findings, "claim_rows", lambda study, nominal: [])
    assert findings.monte_carlo_finding(study) is None


def _part(blocks):
    return lambda settings, op, progress: list(blocks)


def test_the_comparison_leads_and_the_parameters_close_the_report(monkeypatch) -> None:
    fig = build.Figure()
    comparison = Table("paper_comparison", "ours and the paper's", ("a",), ((1.0,),))
    monkeypatch.setattr(build, "PARTS", (
        ("Damping", "damping", "d", _part([document.Text("d"),
                                           document.Finding("damping", "Damped.")])),
        ("Experiments", "experiments", "e", _part([
            document.Text("e"), comparison, document.FigureBlock("exp", "Runs.", fig),
            document.Finding("tracking", "Tracked.")])),
    ))
    settings = build.ReportSettings(PAPER_RIG, "test", fast=False)
    sections = build.build_sections(settings, lambda _m: None)
    assert [s.anchor for s in sections] == ["paper-comparison", "damping", "experiments",
                                            "model"]
    assert sections[0].blocks[-1] is comparison
    assert comparison not in sections[2].blocks
    assert sections[-1].title.startswith("Appendix")
    assert any(isinstance(b, Table) and b.name == "parameters" for b in sections[-1].blocks)
    # fast: every figure and table the fast settings change is labelled, findings too
    fast = build.build_sections(build.ReportSettings(PAPER_RIG, "test", fast=True),
                                lambda _m: None)
    exp = fast[2].blocks
    assert exp[0].text.startswith("Fast mode (--fast): RK4 instead of CVODES")
    assert next(b for b in exp if isinstance(b, document.FigureBlock)).caption.endswith(
        "not comparable with the default report]")
    assert next(b for b in exp if isinstance(b, document.Finding)).text.endswith(
        "[fast mode]")
    assert fast[0].blocks[-1].notes[-1].startswith("fast mode: RK4")
    # the damping table and its finding do not change with --fast: no label
    assert next(b for b in fast[1].blocks if isinstance(b, document.Finding)).text == "Damped."


def test_the_fast_bode_label_states_the_computed_compliance_difference() -> None:
    label, unchanged = build._fast_bode(build.ReportSettings(PAPER_RIG, "test", fast=True))
    m = re.search(r"differs by up to ([0-9.e+-]+) %", label)
    assert m and 0.0 <= float(m.group(1)) < 100.0 and unchanged == ()
    assert label.startswith("150 instead of 500 frequency points")


def test_the_gain_locus_colour_bar_overlaps_no_title_or_axes() -> None:
    # Three gain sweeps of stand-in poles (z-plane, Ts = 1 ms), drawn, then every title's
    # and every axes' box compared with the colour bar's.
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    from smehs_sym.presentation import locus

    values = 2.0 ** np.linspace(-2.0, 2.0, 5)
    poles = np.exp(1e-3 * np.array([[complex(-20.0 * v, 35.0), complex(-400.0, 500.0 * v)]
                                    for v in values]))
    sweeps = tuple(stub(gain_name=g, paper_value=1.0, left_out=(),
                        locus=stub(poles=poles, values=values, sample_time=1e-3))
                   for g in ("k1", "k2", "k3"))
    fig = locus.figure_gains(stub(gain_sweeps=sweeps))
    renderer = FigureCanvasAgg(fig).get_renderer()
    fig.draw(renderer)
    axes = [a for a in fig.axes if a.get_label() != "<colorbar>"]
    bars = [a for a in fig.axes if a.get_label() == "<colorbar>"]
    assert len(axes) == 6 and len(bars) >= 1
    for bar in (b.get_tightbbox(renderer) for b in bars):
        for ax in axes:
            assert not bar.overlaps(ax.title.get_window_extent(renderer)), ax.get_title()
            assert not bar.overlaps(ax.get_tightbbox(renderer)), ax.get_title()
    # and no two columns' titles overlap each other
    titles = [ax.title.get_window_extent(renderer) for ax in axes]
    assert not any(a.overlaps(b) for k, a in enumerate(titles) for b in titles[k + 1:])
