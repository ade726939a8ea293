"""Column look-up every format's reader shares (its own module, so the readers need not import the façade).

A requested column matches a header name exactly, or the one header name that is it followed by
its units in brackets: ``PPT1`` matches ``PPT1 [kPa]``, ``time`` matches ``time [s]`` or ``time (ms)``.
"""
from __future__ import annotations

import re
from pathlib import Path

import pandas as pd

from data_schemas.errors import InputError

_BRACKETED = re.compile(r"^(?P<name>.*?)\s*(?:\[(?P<u1>[^\[\]]*)\]|\((?P<u2>[^()]*)\))$")


def split_units(header: str) -> tuple[str, str | None]:
    """'PPT1 [kPa]' → ('PPT1', 'kPa'); a name without bracketed units → (name, None)."""
    m = _BRACKETED.match(header.strip())
    if not m or not m["name"]:
        return header.strip(), None
    return m["name"], (m["u1"] if m["u1"] is not None else m["u2"]).strip()


def resolve_columns(names: list[str], columns: list[str] | None, source: str | Path) -> dict[str, str]:
    """Requested column → the header name it matches (exactly, else by its name before bracketed units).

    A column no header matches is one line listing what the file has; one that two bracketed headers
    match is one line naming both."""
    out: dict[str, str] = {}
    for col in columns or []:
        if col in names:
            out[col] = col
            continue
        hits = [n for n in names if split_units(n)[0] == col]
        if len(hits) > 1:
            raise InputError(f"{source}: column {col!r} matches {hits[0]!r} and {hits[1]!r}: name the one you mean in full")
        if not hits:
            shown = ", ".join(repr(c) for c in names[:12]) + (", ..." if len(names) > 12 else "")
            raise InputError(f"{source}: column {col!r} not found (the file has {shown})")
        out[col] = hits[0]
    return out


def require_columns(df: pd.DataFrame, columns: list[str] | None, source: str | Path) -> None:
    """Every requested column must be in the file: else one line listing what the file has."""
    resolve_columns(list(df.columns), columns, source)
