"""Report commands: ``reproduce`` (the paper's results) and ``report`` (any mechanism)."""

from __future__ import annotations

import time
from pathlib import Path

from flexnet.cli.common import UsageError, command, emit, note
from flexnet.cli.options import add_common, check_given, load_from_args, parse_assignments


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
        from flexnet.paper.reproduce import KIND, reproduce
        from flexnet.viz.report import check_folder, plain_text, write

        out = Path(args.out)
        check_folder(out, KIND, args.force)  # before the work, not after
        report = reproduce(_progress(args))
        write(report, out, args.force)
        summary = {s.key: plain_text(s.note) for s in report.sections}
        emit(
            args,
            {"report": str(out / "report.html"), "results": str(out / "results.json"), "notes": summary},
            lambda: "\n".join(
                [f"wrote {out / 'report.html'} and {out / 'results.json'}"]
                + [f"- {s.title}: {plain_text(s.note)}" for s in report.sections]
            ),
        )

    return run


def _grid(items):
    from flexnet.cli.options import parse_ranges

    grid = parse_ranges(items, "--grid")
    for name, given in grid.items():
        if given.values.size < 2:
            raise UsageError(f"--grid {name}: N must be at least 2")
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
        help="parameters of the CNMP map (one or two); START and STOP may carry units (L=45mm:50mm:3), "
        "bare numbers are SI in the parameter's dimension",
    )
    parser.add_argument(
        "--out", metavar="DIR", help="output folder (default flexnet-report-NAME, NAME the mechanism's)"
    )
    _add_force(parser)

    def run(args):
        from flexnet.studies.mechanism_report import mechanism_report
        from flexnet.viz.report import check_folder, write

        grid = _grid(args.grid)
        if len(grid) > 2:
            raise UsageError("--grid: give at most two parameters for the CNMP map")
        mech = load_from_args(args)
        check_given(args, mech, list(grid.values()), "--grid")
        out = Path(args.out or f"flexnet-report-{mech.name}")
        check_folder(out, f"the report of {mech.name}", args.force)  # before the work, not after
        report = mechanism_report(
            mech,
            Path(args.file),
            parse_assignments(args.set),
            args.input,
            args.output,
            {name: given.values for name, given in grid.items()},
            _progress(args),
        )
        write(report, out, args.force)
        if not args.quiet:
            print(f"wrote {out / 'report.html'} and {out / 'results.json'}")

    return run
