"""What ingest understood, in a few lines: files read, channels per kind, rates, time spans, units taken.

``ingest_summary(ds)`` reads a raw or processed Dataset: its ``history`` (the ``read`` and ``to_si`` steps
of ``labtools.ingest``) and its sensor coordinates, so the summary says what the history records.
"""
from __future__ import annotations

import ast
import re
from collections import Counter

import numpy as np
import xarray as xr

from data_schemas.variables import attrs
from labtools.history import history_steps

_STEP = re.compile(r"^\S+ ([\w.]+)\((.*)\)$")
#: raw variable of each sensor kind (for its SI units)
_VARIABLE = {"lvdt": "lvdt_displacement", "pore_pressure": "pore_pressure", "accelerometer": "acceleration"}


def _steps(ds: xr.Dataset, name: str) -> list[dict]:
    """The arguments of each history step called ``name``, as Python values (a bare name as its text)."""
    out = []
    for line in history_steps(ds):
        m = _STEP.match(line)
        if m is None or m.group(1) != name:
            continue
        args = {}
        for kw in ast.parse(f"f({m.group(2)})", mode="eval").body.keywords:
            try:
                args[kw.arg] = ast.literal_eval(kw.value)
            except ValueError:  # a bare name such as nan or inf: keep it as written
                args[kw.arg] = ast.unparse(kw.value)
        out.append(args)
    return out


def _span(start: float, end: float) -> str:
    return f"{start:g} to {end:g} s"


def _units_taken(ds: xr.Dataset) -> list[str]:
    """'pore_pressure kPa → Pa' per sensor kind; ids where one kind is written in several units."""
    if "sensor_units" not in ds.coords or ds.sizes.get("sensor", 0) == 0:
        return [f"{a['quantity']} {a['units']} → {attrs(a['quantity'])['units']}"
                for a in _steps(ds, "labtools.ingest.to_si") if "quantity" in a]
    out = []
    kinds = ds["sensor_kind"].values
    for kind in dict.fromkeys(kinds):
        groups: dict[str, list[str]] = {}
        for sid, k, u in zip(ds["sensor"].values, kinds, ds["sensor_units"].values):
            if k == kind:
                groups.setdefault(str(u) + (" (scale, offset)" if u == "V" else ""), []).append(str(sid))
        taken = ", ".join(u if len(groups) == 1 else f"{u} ({', '.join(ids)})" for u, ids in groups.items())
        out.append(f"{kind} {taken} → {attrs(_VARIABLE[kind])['units']}")
    return out


def ingest_summary(ds: xr.Dataset) -> list[str]:
    """A few lines: per file read its channels, rate and span; channels per kind; the time axis; units taken."""
    reads = _steps(ds, "labtools.ingest.read")
    if not reads:
        return []
    files = "; ".join(f"{a['file']} ({len(a['columns']) - 1} channel{'s' if len(a['columns']) != 2 else ''}, "
                      f"{a['rate_hz']:g} Hz, {_span(a['start_s'], a['end_s'])}"
                      f"{'' if a.get('time_units', 's') == 's' else ', time in ' + a['time_units']})" for a in reads)
    lines = [f"read {len(reads)} file{'s' if len(reads) > 1 else ''}: {files}"]
    if "sensor_kind" in ds.coords and ds.sizes.get("sensor", 0):
        per_kind = Counter(str(k) for k in ds["sensor_kind"].values)
        lines.append("channels: " + ", ".join(f"{n} {k}" for k, n in per_kind.items()))
    else:
        quantities = [a["quantity"] for a in _steps(ds, "labtools.ingest.to_si") if "quantity" in a]
        lines.append("channels: " + ", ".join(quantities))
    if "time" in ds.coords and ds.sizes["time"] > 1:
        t = ds["time"].values
        rate = ds.attrs.get("sampling_rate_hz")
        at = f"{rate:g} Hz, " if rate is not None and np.isfinite(rate) else ""
        lines.append(f"time axis: {at}{_span(float(t[0]), float(t[-1]))} ({t.size} samples)")
    lines.append("units taken: " + "; ".join(_units_taken(ds)))
    return lines
