"""The column check every format's reader makes (its own module, so the readers need not import the façade)."""
from __future__ import annotations

from pathlib import Path

import pandas as pd

from data_schemas.errors import InputError


def require_columns(df: pd.DataFrame, columns: list[str] | None, source: str | Path) -> None:
    """Every requested column must be in the file: else one line listing what the file has."""
    if not columns:
        return
    have = list(df.columns)
    for col in columns:
        if col not in have:
            shown = ", ".join(repr(c) for c in have[:12]) + (", ..." if len(have) > 12 else "")
            raise InputError(f"{source}: column {col!r} not found (the file has {shown})")
