"""Print the SMEHS model summary and an operating point of the rig.

Usage: smehs-sym summary [--position M] [--velocity M/S] [--load N] [--p2 PA]
       [--params FILE.toml] [--format text|csv|json|markdown] [--out DIR]
"""

from __future__ import annotations

from smehs_sym.cli.common import (
    OneLineParser,
    add_point_options,
    solve_point,
)
from smehs_sym.cli.output import (
    emit,
    parameters_of,
    parse_rig_command,
)
from smehs_sym.presentation import summary
from smehs_sym.presentation.output import Document
from smehs_sym.presentation.parameter_docs import shared_doc


@shared_doc
def main(argv: list[str] | None = None) -> int:
    """``smehs-sym summary``: print the model's signals, the rig's parameters and one
    operating point (``--position --velocity --load --p2``, default the paper's).

    Parameters
    ----------
    argv : list of str or None
        An operating point (``--position --velocity --load --p2``), a rig file and
        the output format; None: from ``sys.argv``.

    Returns
    -------
    int
        Zero: the summary is printed.

    {{bad_options}}
    """
    parser = OneLineParser.command("summary", __doc__)
    add_point_options(parser)
    args, rig = parse_rig_command(parser, argv, 3)
    op = solve_point(args, rig)
    used = {"position": op.position, "velocity": op.velocity, "load_force": op.load_force,
            "p2": op.p2}
    doc = Document(parser.prog, parameters_of(args, resolved=used), (
        summary.signals_table(), summary.parameters_table(rig),
        summary.operating_point_table(op)))
    text = "\n\n".join((summary.format_signals(), summary.format_parameters(rig),
                         summary.format_operating_point(op))) + "\n"
    return emit(args, doc, {"text": lambda: text})
