"""The numpydoc entries that many presentation and CLI functions share.

A docstring line ``{{key}}`` in a function decorated with :func:`shared_doc` becomes the
section heading and the entry :data:`ENTRIES` ``[key]`` (further entries of the section
follow it in the docstring as usual; a bare entry's heading is in the docstring), so
that the argument every formatter of a study takes, or the error every command raises,
is described once (:mod:`smehs_sym.docstrings`).
"""

from __future__ import annotations

from smehs_sym.docstrings import fill_from

_ENTRIES = {
    "paper_experiments": """data : PaperExperiments
    A run of :func:`smehs_sym.paper.experiments.run_paper_experiments`.""",
    "directions_study": """study : DirectionsStudy
    The both-directions study
    (:func:`smehs_sym.paper.directions_study.run_directions_study`).""",
    "design_study": """study : DesignStudy
    The measured study.""",
    "identification_result": """result : IdentificationResult
    The fit.""",
    "monte_carlo_study": """study : MonteCarloStudy
    A run of :func:`smehs_sym.paper.monte_carlo.run_monte_carlo`.""",
    "rig_sensitivity": """s : RigSensitivity
    The study of :func:`smehs_sym.paper.sensitivity.rig_sensitivity`.""",
    "cell_value": """value : object
    The cell (float, int, str, bool or None).""",
    "cell_formatter": """cell : callable
    As for :meth:`text_rows`.""",
    "report_part": """{{report_settings}}
op : OperatingPoint
    The paper's operating point solved on ``settings.rig``.
progress : callable
    Told what is being computed (one line each).""",
    "parser": """parser : argparse.ArgumentParser
    The parser to extend.""",
    "option_text": """text : str
    The option's value.""",
}

_RAISES = {
    "bad_options": """ArgumentsError
    For bad options (exit 2).""",
}

_BARE = {
    "rig": """rig : RigParameters
    The rig.""",
    "report_settings": """settings : ReportSettings
    The rig and how thoroughly (``fast``, Monte-Carlo runs, workers).""",
}
"""Entries without a heading: the docstring holds its section heading and the entries
around it (a report part that does not use ``op`` or ``progress`` says so in its own)."""

ENTRIES: dict[str, str] = {
    **_BARE,
    **{key: "Parameters\n----------\n" + entry for key, entry in _ENTRIES.items()},
    **{key: "Raises\n------\n" + entry for key, entry in _RAISES.items()},
}
"""Placeholder -> a section heading (``Parameters`` or ``Raises``) and its first entry, or
(:data:`_BARE`) an entry alone."""

shared_doc = fill_from(ENTRIES)
"""Decorator filling the ``{{key}}`` lines of a docstring from :data:`ENTRIES`."""
