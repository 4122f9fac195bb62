"""The figures and numbers of docs/beyond-the-paper.md: runs the three
sections of ``flexnet reproduce`` that go beyond the paper
(flexnet.paper.reproduce.beyond_the_paper), prints each section's note and how long
it took, and writes its figures, small, as docs/beyond-*.png.

    python benchmarks/beyond_the_paper.py            # about 15 s; rewrites the figures
    python benchmarks/beyond_the_paper.py --smoke    # the notes only, no figures written

The page's numbers are checked against the library by tests/test_report.py.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from flexnet.format.library import resolve
from flexnet.model.mechanism import load
from flexnet.paper.reproduce import FIG6_GRID, beyond_the_paper
from flexnet.studies import cnmp_map
from flexnet.viz.figures import save
from flexnet.viz.report import plain_text, section_figures

DOCS = Path(__file__).resolve().parent.parent / "docs"
#: Resolution of the docs figures [dpi] (the report embeds them at 150).
DPI = 70


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--out", default=str(DOCS), help="folder of the figures (default docs/)")
    p.add_argument("--smoke", action="store_true", help="print the notes, write no figures")
    args = p.parse_args(argv)
    t0 = time.perf_counter()

    def step(message: str) -> None:
        print(f"[{time.perf_counter() - t0:5.1f} s] {message}", flush=True)

    fig6 = cnmp_map(load(resolve("sr4dof")), "P", "X1", FIG6_GRID)
    for section in beyond_the_paper(fig6, step):
        print(f"\n## {section.title}\n\n{plain_text(section.note)}\n")
        for name, fig in (section_figures(section) if not args.smoke else {}).items():
            if not args.smoke:
                path = Path(args.out) / f"beyond-{name}.png"
                save(fig, path, dpi=DPI)
                print(f"wrote {path} ({path.stat().st_size // 1024} kB)")
    print(f"\ntotal {time.perf_counter() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
