"""Recording folders made on the fly for the lab-side tests: a TOML writer and a valid base test.toml."""
from __future__ import annotations

import copy
from pathlib import Path

import numpy as np


def _value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{_key(k)} = {_value(x)}" for k, x in v.items()) + " }"
    return repr(float(v)) if isinstance(v, float) else str(v)


def _key(k: str) -> str:
    return k if k.replace("_", "").replace("-", "").isalnum() else _value(k)


def toml_text(data: dict, prefix: str = "") -> str:
    """Tables as [a.b], lists of tables as [[a]], everything else inline (enough for test.toml)."""
    lines, tables = [], []
    for k, v in data.items():
        if isinstance(v, dict) and not (prefix.endswith("channels") or k == "colour"):
            tables.append((k, v, False))
        elif isinstance(v, list) and v and all(isinstance(x, dict) for x in v):
            tables.append((k, v, True))
        else:
            lines.append(f"{_key(k)} = {_value(v)}")
    out = "\n".join(lines) + ("\n" if lines else "")
    for k, v, many in tables:
        name = f"{prefix}.{_key(k)}" if prefix else _key(k)
        for item in (v if many else [v]):
            out += f"\n[[{name}]]\n" if many else f"\n[{name}]\n"
            out += toml_text(item, name)
    return out


BASE = {
    "test": {"id": "t1", "kind": "quick_tank", "description": "made by a test"},
    "container": {"length_m": 0.5, "height_m": 0.6, "width_m": 0.4},
    "soil": {
        "name": "test sand", "relative_density": 0.4, "specific_gravity": 2.65, "e_min": 0.55, "e_max": 0.9,
        "friction_angle_deg": 32.0, "cohesion_kpa": 0.0, "dilatancy_angle_deg": 2.0, "youngs_modulus_mpa": 10.0,
        "poisson_ratio": 0.3, "permeability_m_s": 1e-4, "surface": [[0.0, 0.4], [0.5, 0.4]],
    },
    "water": {"level_m": 0.42, "density_kg_m3": 1000.0, "viscosity_pa_s": 1e-3},
    "motion": {"kind": "harmonic", "amplitude_mm": 5.0, "frequency_hz": 2.0, "duration_s": 5.0},
}


def sensor(id: str, kind: str, file: str, column: str | None = None, units: str | None = None, x=0.25, z=0.2, **extra):
    """A [[sensors]] table with sensible defaults."""
    units = units or {"lvdt": "mm", "pore_pressure": "kPa", "accelerometer": "g"}[kind]
    return {"id": id, "kind": kind, "x_m": x, "z_m": z, "file": file, "column": column or id, "units": units, **extra}


def write_csv(path: Path, columns: dict[str, np.ndarray], comment: str | None = "# written by a test",
              sep: str = ",", newline: str = "\n", fmt: str = "%.10g") -> Path:
    """A data file: optional comment line, a header row, then the columns."""
    names = list(columns)
    data = np.column_stack([np.asarray(columns[n], dtype=float) for n in names])
    rows = [sep.join(names)] + [sep.join(fmt % v for v in row) for row in data]
    if comment:
        rows.insert(0, comment)
    Path(path).write_bytes((newline.join(rows) + newline).encode())
    return Path(path)


def tank_folder(folder: Path, sensors: list[dict], files: dict[str, dict[str, np.ndarray]] | None = None,
                **tables) -> Path:
    """A model-test folder: BASE updated with ``tables`` (dicts merge into the base table), sensors, CSVs."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    data = copy.deepcopy(BASE)
    for k, v in tables.items():
        if v is None:
            data.pop(k, None)  # drop the table
        elif isinstance(v, dict) and isinstance(data.get(k), dict) and not (k == "motion" and v.get("kind") != data[k]["kind"]):
            data[k].update(v)  # change some keys of a base table
        else:
            data[k] = v  # a new table, or a motion of another kind
    data["sensors"] = sensors
    for name, cols in (files or {}).items():
        write_csv(folder / name, cols)
    (folder / "test.toml").write_text(toml_text(data))
    return folder


def sine_file(rate_hz: float, t_end: float, **channels) -> dict[str, np.ndarray]:
    """{'time': ..., name: f(t)} for callables ``channels`` sampled at ``rate_hz``."""
    t = np.arange(int(round(t_end * rate_hz)) + 1) / rate_hz
    return {"time": t, **{k: f(t) for k, f in channels.items()}}
