"""The README's reproduction table: the paper's claims and values (data, ``paper_values.toml``)
beside skimmer's (:mod:`skimmer.analysis.claims`, :mod:`skimmer.analysis.claims_fig7`), rendered
as rows and as markdown."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any, Optional, TypedDict

from . import claims_fig7  # noqa: F401  (registers the Fig 7 rows)
from ._common import paper_values
from .claims import CLAIMS
from .table_inputs import compute_table_inputs


class TableRow(TypedDict):
    claim: str
    paper: str
    skimmer: str
    agreement: str
    command: str
    note: str


def reproduction_table(
    quick: bool = False, results: Optional[Mapping[str, Any]] = None, threads: Optional[int] = None
) -> list[TableRow]:
    """The README's reproduction table: each quantitative claim of the paper, the paper's
    value, skimmer's, whether they agree, and the command that computes skimmer's value, in the
    order of ``paper_values.toml``. ``results``: :func:`compute_table_inputs`'s dict (computed here
    when ``None``)."""
    r = dict(results) if results is not None else compute_table_inputs(quick, threads)
    values = paper_values()
    if set(values) != set(CLAIMS):
        raise KeyError(
            f"paper_values.toml and the claim functions disagree: only in the file {sorted(set(values) - set(CLAIMS))}, "
            f"only in the code {sorted(set(CLAIMS) - set(values))}"
        )
    rows: list[TableRow] = []
    for key, e in values.items():
        cells = CLAIMS[key](r, e)
        if (cells.agreement is None) == ("agreement" not in e):
            raise ValueError(f"{key}: give the verdict either in paper_values.toml or in its claim function, once")
        rows.append(
            TableRow(
                claim=e["claim"],
                paper=e["paper"],
                skimmer=cells.skimmer,
                agreement=e["agreement"] if cells.agreement is None else cells.agreement,
                command=e["command"],
                note=str(e.get("note", "")).format_map(cells.fields),
            )
        )
    return rows


def table_markdown(rows: Sequence[TableRow]) -> str:
    """The rows as a GitHub markdown table."""

    def esc(s: str) -> str:
        return s.replace("|", "\\|")

    out = ["| claim | paper | skimmer | agreement | command | note |", "|---|---|---|---|---|---|"]
    for r in rows:
        cells = (r["claim"], r["paper"], r["skimmer"], r["agreement"], f"`{r['command']}`", r["note"])
        out.append("| " + " | ".join(esc(c) for c in cells) + " |")
    return "\n".join(out) + "\n"
