"""Rich display in Jupyter: flexnet's results shown as HTML tables.

The model, analysis and study classes know nothing of presentation.  Here
IPython's HTML formatter learns, for each of them, the table of
:mod:`flexnet.viz.display` that shows it; ``import flexnet`` calls
:func:`register` when it runs inside IPython, so a cell ending in a
:class:`~flexnet.model.linear.LinearModel`, :class:`~flexnet.analysis.modal.Modes`,
:class:`~flexnet.analysis.channel_zeros.ChannelZeros` or
:class:`~flexnet.studies.sweep.results.SweepResult` shows its table.
"""

from __future__ import annotations

from typing import Any

from flexnet.viz import display

__all__ = ["HTML", "register"]

#: (module, class) → the function giving its HTML table.
HTML = {
    ("flexnet.model.linear", "LinearModel"): display.linear_model_html,
    ("flexnet.analysis.modal", "Modes"): display.modes_html,
    ("flexnet.analysis.channel_zeros", "ChannelZeros"): display.channel_zeros_html,
    ("flexnet.studies.sweep.results", "SweepResult"): display.sweep_result_html,
}


def register(shell: Any) -> None:
    """Teach the HTML formatter of IPython ``shell`` flexnet's tables.

    Classes are named, not imported (``for_type_by_name``): registering does
    not load the numerical modules.
    """
    formatter = shell.display_formatter.formatters["text/html"]
    for (module, name), html in HTML.items():
        formatter.for_type_by_name(module, name, html)
