"""Snapshot streaming to netCDF (contract §4) and the ParaView files."""
from __future__ import annotations

import tracemalloc
import xml.etree.ElementTree as ET

import numpy as np
import pytest
import xarray as xr

from data_schemas.variables import attrs
from sph.output import SnapshotWriter
from sph.vtk import snapshot_name, write_pvd, write_vtu

VARS = ("x", "z", "vx", "vz", "rho", "p")


def _state(n: int, t: float) -> dict[str, np.ndarray]:
    base = np.arange(n, dtype=np.float64)
    return {name: base * (j + 1) + t for j, name in enumerate(VARS + ("sxx", "porosity"))}


def test_writer_matches_contract_and_reads_with_xarray(tmp_path):
    phase = np.array([0, 1, 1, 2, 2], dtype=np.int8)
    path = tmp_path / "sim.nc"
    with SnapshotWriter(path, phase, VARS + ("sxx", "porosity"), {"scene": "name = 'x'", "dx": 0.01}) as w:
        for k in range(3):
            w.write(0.1 * k, _state(5, 0.1 * k))
        w.set_attrs(steps=42)
    with xr.open_dataset(path) as ds:
        assert dict(ds.sizes) == {"time": 3, "particle": 5}
        assert ds["phase"].dims == ("particle",) and ds["phase"].values.tolist() == phase.tolist()
        for name in VARS + ("sxx", "porosity"):
            assert ds[name].dims == ("time", "particle")
            assert {k: ds[name].attrs[k] for k in ("units", "long_name")} == attrs(name)
        np.testing.assert_allclose(ds["time"], [0.0, 0.1, 0.2])
        np.testing.assert_allclose(ds["z"].isel(time=2), np.arange(5) * 2 + 0.2, rtol=1e-6)
        # stresses are NaN on boundary and water particles, values on soil particles; porosity is everywhere
        assert np.all(np.isnan(ds["sxx"].values[:, :3])) and np.all(np.isfinite(ds["sxx"].values[:, 3:]))
        np.testing.assert_allclose(ds["porosity"].values[2], _state(5, 0.2)["porosity"], rtol=1e-6)
        assert ds.attrs["steps"] == 42 and ds.attrs["dx"] == 0.01 and ds.attrs["scene"] == "name = 'x'"
        assert ds["time"].attrs["units"] == "s"


def test_resumed_writer_appends_from_the_given_record(tmp_path):
    phase = np.ones(4, dtype=np.int8)
    path = tmp_path / "sim.nc"
    with SnapshotWriter(path, phase, ("x",), {}) as w:
        for k in range(3):
            w.write(float(k), _state(4, 100.0 + k))  # record 2 is 'stale' (after the checkpoint)
    with SnapshotWriter(path, phase, ("x",), {}, resume_at=2) as w:
        w.write(2.0, _state(4, 2.0))
        w.write(3.0, _state(4, 3.0))
    with xr.open_dataset(path) as ds:
        np.testing.assert_allclose(ds["time"], [0, 1, 2, 3])
        np.testing.assert_allclose(ds["x"][:, 0], [100, 101, 2, 3])
    with pytest.raises(ValueError, match="particle count"):
        SnapshotWriter(path, np.ones(5, dtype=np.int8), ("x",), {}, resume_at=2)


def _peak_bytes(path, n_snapshots: int, n: int) -> int:
    phase = np.ones(n, dtype=np.int8)
    state = _state(n, 0.0)
    tracemalloc.start()
    with SnapshotWriter(path, phase, VARS, {}) as w:
        for k in range(n_snapshots):
            w.write(float(k), state)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return peak


def test_streaming_memory_is_flat_and_file_grows(tmp_path):
    """Peak Python memory does not grow with the number of snapshots; the file does (one record each)."""
    n = 5000
    short, long_ = tmp_path / "a.nc", tmp_path / "b.nc"
    peak_short = _peak_bytes(short, 5, n)
    peak_long = _peak_bytes(long_, 60, n)
    snapshot_bytes = len(VARS) * n * 8
    assert peak_long - peak_short < 2 * snapshot_bytes, (peak_short, peak_long)  # 55 kept snapshots would be 27x
    assert long_.stat().st_size > short.stat().st_size + 40 * len(VARS) * n * 0.5  # grows by records (compressed)


def test_vtu_and_pvd_parse(tmp_path):
    n = 7
    phase = np.array([0, 0, 1, 1, 1, 1, 1], dtype=np.int8)
    for k in range(2):
        write_vtu(tmp_path / snapshot_name("sim", k), 0.5 * k, phase, _state(n, 0.5 * k), VARS)
    pvd = write_pvd(tmp_path / "sim.pvd", np.array([0.0, 0.5]), "sim")
    sets = ET.parse(pvd).getroot().findall("./Collection/DataSet")
    assert [float(s.get("timestep")) for s in sets] == [0.0, 0.5]
    root = ET.parse(tmp_path / sets[1].get("file")).getroot()
    assert root.get("type") == "UnstructuredGrid"
    piece = root.find("./UnstructuredGrid/Piece")
    assert int(piece.get("NumberOfPoints")) == n and int(piece.get("NumberOfCells")) == n
    arrays = {a.get("Name"): np.array(a.text.split(), dtype=float) for a in root.iter("DataArray")}
    pts = arrays["points"].reshape(n, 3)
    state = _state(n, 0.5)
    np.testing.assert_allclose(pts[:, 0], state["x"], rtol=1e-6)
    np.testing.assert_allclose(pts[:, 2], state["z"], rtol=1e-6)
    np.testing.assert_allclose(pts[:, 1], 0.0)
    np.testing.assert_allclose(arrays["velocity"].reshape(n, 3)[:, [0, 2]], np.stack([state["vx"], state["vz"]], 1), rtol=1e-6)
    np.testing.assert_allclose(arrays["p"], state["p"], rtol=1e-6)
    assert arrays["phase"].tolist() == phase.tolist()
    assert arrays["types"].tolist() == [1] * n and arrays["offsets"].tolist() == list(range(1, n + 1))
    assert arrays["TimeValue"].tolist() == [0.5]
