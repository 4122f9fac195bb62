"""Report commands: ``reproduce`` (the paper's results) and ``report`` (any mechanism)."""

from __future__ import annotations

import time
from pathlib import Path

from ..cli import UsageError, add_common, command, emit, load_from_args, note, parse_assignments


def _progress(args):
    start = time.perf_counter()

    def step(message: str) -> None:
        if getattr(args, "verbose", False) or not getattr(args, "quiet", False):
            note(args, f"[{time.perf_counter() - start:5.1f} s] {message}")

    return step


def _add_force(parser) -> None:
    parser.add_argument(
        "--force", action="store_true", help="replace a different report already in the output folder"
    )


@command("reproduce", "regenerate the paper's tables and figures into report.html and results.json")
def _reproduce(parser):
    parser.add_argument(
        "--out", default="flexnet-report", metavar="DIR", help="output folder (default flexnet-report)"
    )
    parser.add_argument("--json", action="store_true", help="print results.json to stdout")
    _add_force(parser)

    def run(args):
        from ..report import reproduce

        report = reproduce(Path(args.out), _progress(args), force=args.force)
        out = Path(args.out)
        summary = {s.key: s.note for s in report.sections}
        emit(
            args,
            {"report": str(out / "report.html"), "results": str(out / "results.json"), "notes": summary},
            lambda: "\n".join(
                [f"wrote {out / 'report.html'} and {out / 'results.json'}"]
                + [f"- {s.title}: {s.note}" for s in report.sections]
            ),
        )

    return run


def _grid(items):
    import numpy as np

    grid = {}
    for name, value in parse_assignments(items, "--grid").items():
        parts = str(value).split(":")
        try:
            start, stop, count = float(parts[0]), float(parts[1]), int(parts[2])
        except (ValueError, IndexError):
            raise UsageError(f"--grid expects NAME=START:STOP:N, got `{name}={value}`") from None
        if count < 2:
            raise UsageError(f"--grid {name}: N must be at least 2")
        grid[name] = np.linspace(start, stop, count)
    return grid


@command("report", "an HTML report for any mechanism: DOF, operating point, modes, Bode, zeros, CNMP map")
def _report(parser):
    add_common(parser, json_flag=False)
    parser.add_argument("--input", required=True, metavar="IN")
    parser.add_argument("--output", required=True, metavar="OUT")
    parser.add_argument(
        "--grid",
        action="append",
        default=[],
        metavar="NAME=START:STOP:N",
        help="parameters of the CNMP map (one or two)",
    )
    parser.add_argument(
        "--out", metavar="DIR", help="output folder (default flexnet-report-NAME, NAME the mechanism's)"
    )
    _add_force(parser)

    def run(args):
        from ..report import check_folder, mechanism_report

        grid = _grid(args.grid)
        if len(grid) > 2:
            raise UsageError("--grid: give at most two parameters for the CNMP map")
        mech = load_from_args(args)
        out = Path(args.out or f"flexnet-report-{mech.name}")
        check_folder(out, f"the report of {mech.name}", args.force)  # before the work, not after
        report = mechanism_report(
            mech, Path(args.file), parse_assignments(args.set), args.input, args.output, grid, _progress(args)
        )
        report.write(out, args.force)
        if not args.quiet:
            print(f"wrote {out / 'report.html'} and {out / 'results.json'}")

    return run
