"""Write the analysis report of the rig (``make report``).

Usage: python analysis/report.py --out DIR [--params FILE.toml]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _common import add_params_option, load_params, run_cli  # noqa: E402
from model_summary import (  # noqa: E402
    format_operating_point,
    format_parameters,
    format_signals,
)

from smehs_sym.operating_point import solve_operating_point  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="report", help="output folder")
    add_params_option(parser)
    args = parser.parse_args(argv)
    params = load_params(args.params)
    op = solve_operating_point(0.14, 0.0, 50e3, 2.5e6, params)
    text = "\n\n".join([format_signals(), format_parameters(params),
                        format_operating_point(op)])
    print(text)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "index.md").write_text("# smehs-sym report\n\n```\n" + text + "\n```\n")
    print(f"\nreport written to {out / 'index.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(run_cli(main))
