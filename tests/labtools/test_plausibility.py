"""Issue 17: mistakes that used to give exit 0 and wrong numbers are refused (one line, the sensor or
file named, the fix said) or warned of; the same recording written correctly goes through silently."""
from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from lab_folders import sensor, tank_folder, toml_text

from data_schemas.errors import InputError, InputWarning
from labtools.derive import derive
from labtools.ingest import ingest
from pipelines.cli import main

RHO_G = 1000.0 * 9.81
MOTION = {"kind": "harmonic", "start_s": 2.0, "duration_s": 5.0}  # 2 s at rest for the hydrostatic reference


def _text(path: Path, header: str, rows: np.ndarray, units_row: str | None = None, sep: str = ",") -> None:
    lines = [header] + ([units_row] if units_row else []) + [sep.join(f"{v:.9g}" for v in r) for r in rows]
    path.write_text("\n".join(lines) + "\n")


def _two_loggers(tmp_path, pp_header="time,P1", pp_time_scale=1.0, pp_kpa_scale=1.0, pp_units="kPa",
                 pp_units_row=None, file_tables=None, pp_z=0.2, **pp_kw) -> Path:
    """Accelerometers at 1 kHz in one file, a pore-pressure transducer at 100 Hz in another, over 10 s;
    the transducer reads the hydrostatic pressure at its height, in kPa (times ``pp_kpa_scale``)."""
    folder = tmp_path / "rec"
    acc = sensor("A1", "accelerometer", "acc.csv", x=0.25, z=0.1)
    pp = sensor("P1", "pore_pressure", "pp.csv", units=pp_units, x=0.25, z=pp_z, **pp_kw)
    tank_folder(folder, [acc, pp], motion=MOTION)
    if file_tables:
        with (folder / "test.toml").open("a") as fh:
            fh.write("\n" + toml_text({"files": file_tables}))
    t = np.arange(10001) / 1000.0
    _text(folder / "acc.csv", "time,A1", np.column_stack([t, 0.1 * np.sin(2 * np.pi * 2 * t) * (t > 2)]))
    tp = np.arange(1001) / 100.0
    u = RHO_G * max(0.42 - pp_z, 0.0) / 1e3 + 0.5 * (tp > 3)  # kPa: hydrostatic, then 0.5 kPa excess
    _text(folder / "pp.csv", pp_header, np.column_stack([tp * pp_time_scale, u * pp_kpa_scale]), pp_units_row)
    return folder


def _refused(folder, tmp_path, capsys, verb="ingest") -> str:
    """Run the verb; it must exit 2 with one line on stderr and write nothing. Returns the line."""
    out = tmp_path / "out" / "x.nc"
    assert main([verb, str(folder), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"pipeline {verb}: error: "), err
    assert not out.exists() and (not out.parent.exists() or not any(out.parent.iterdir()))
    return err


def _silent_process(folder, tmp_path, capsys) -> xr.Dataset:
    out = tmp_path / "processed.nc"
    assert main(["process", str(folder), "--out", str(out), "--quiet"]) == 0
    assert capsys.readouterr().err == ""
    return xr.load_dataset(out)


# --- time columns -------------------------------------------------------------------------------------

def test_a_logger_writing_milliseconds_is_refused_naming_both_files(tmp_path, capsys):
    folder = _two_loggers(tmp_path, pp_time_scale=1000.0)
    err = _refused(folder, tmp_path, capsys)
    assert "pp.csv: its time spans 10000 s at 0.1 Hz" in err and "acc.csv spans 10 s at 1000 Hz" in err, err
    assert 'set [files."pp.csv"] time_units = "ms"' in err, err


def test_time_units_ms_takes_the_logger_to_seconds(tmp_path, capsys):
    folder = _two_loggers(tmp_path, pp_header="time,P1", pp_time_scale=1000.0,
                          file_tables={"pp.csv": {"time_units": "ms"}})
    _, raw = ingest(folder)
    assert raw.attrs["sampling_rate_hz"] == 1000.0 and float(raw.time[-1]) == pytest.approx(10.0)
    p = raw.pore_pressure.sel(sensor="P1")
    assert float(p.sel(time=1.0)) == pytest.approx(RHO_G * 0.22, rel=1e-6)
    ds = _silent_process(folder, tmp_path, capsys)
    assert float(ds.epwp.sel(sensor="P1").sel(time=5.0)) == pytest.approx(500.0, rel=1e-3)


def test_the_summary_says_a_file_was_taken_in_ms(tmp_path, capsys):
    folder = _two_loggers(tmp_path, pp_time_scale=1000.0, file_tables={"pp.csv": {"time_units": "ms"}})
    assert main(["ingest", str(folder), "--out", str(tmp_path / "raw.nc")]) == 0
    err = capsys.readouterr().err
    assert "pp.csv (1 channel, 100 Hz, 0 to 10 s, time in ms)" in err and "acc.csv (" in err, err


def test_time_units_s_says_the_long_file_is_right(tmp_path):
    folder = _two_loggers(tmp_path, pp_time_scale=1000.0, file_tables={"pp.csv": {"time_units": "s"}})
    _, raw = ingest(folder)  # the files overlap over the first 10 s only: the user said so
    assert float(raw.time[-1]) == pytest.approx(10.0)


def test_a_named_time_column_and_bracketed_names(tmp_path):
    folder = _two_loggers(tmp_path, pp_header="t [ms],P1 [kPa]", pp_time_scale=1000.0,
                          file_tables={"pp.csv": {"time_column": "t", "time_units": "ms"}})
    _, raw = ingest(folder)
    assert float(raw.pore_pressure.sel(sensor="P1").sel(time=1.0)) == pytest.approx(RHO_G * 0.22, rel=1e-6)


def test_time_in_brackets_is_the_time_column(tmp_path):
    folder = _two_loggers(tmp_path, pp_header="time [s],P1 [kPa]")
    _, raw = ingest(folder)
    assert float(raw.time[-1]) == pytest.approx(10.0)


def test_time_ms_by_the_header_needs_time_units(tmp_path, capsys):
    folder = _two_loggers(tmp_path, pp_header="time [ms],P1", pp_time_scale=1000.0)
    err = _refused(folder, tmp_path, capsys)
    assert "pp.csv: time column 'time' is in 'ms' by its header but test.toml takes it in s" in err
    assert 'set [files."pp.csv"] time_units = "ms"' in err, err


def test_a_files_table_for_a_file_no_sensor_reads(tmp_path, capsys):
    folder = _two_loggers(tmp_path, file_tables={"ppp.csv": {"time_units": "ms"}})
    err = _refused(folder, tmp_path, capsys)
    assert "test.toml: [files] ppp.csv: no sensor or [motion] reads file 'ppp.csv'" in err, err


def test_a_bracketed_name_two_headers_match(tmp_path):
    folder = _two_loggers(tmp_path, pp_header="time,P1 [kPa],P1 [V]")
    (folder / "pp.csv").write_text("time,P1 [kPa],P1 [V]\n0,1,2\n0.01,1,2\n")
    with pytest.raises(InputError, match=r"column 'P1' matches 'P1 \[kPa\]' and 'P1 \[V\]': name the one you mean"):
        ingest(folder)


# --- units against the file's own -----------------------------------------------------------------------

def test_units_against_the_header_brackets(tmp_path, capsys):
    folder = _two_loggers(tmp_path, pp_header="time,P1 [kPa]", pp_units="Pa")
    err = _refused(folder, tmp_path, capsys)
    assert ("sensor 'P1': test.toml gives units = 'Pa' but the file gives column 'P1' in 'kPa': "
            "set units = 'kPa', or, if the file is wrong, add skip_checks = [\"header_units\"]") in err, err


def test_units_against_the_units_row(tmp_path, capsys):
    folder = tmp_path / "rec"
    tank_folder(folder, [sensor("A1", "accelerometer", "acc.csv", units="m/s2")], motion=MOTION)
    t = np.arange(1001) / 100.0
    _text(folder / "acc.csv", "time,A1", np.column_stack([t, 0.1 * np.sin(t)]), units_row="s,g")
    err = _refused(folder, tmp_path, capsys)
    assert "acc.csv: sensor 'A1': test.toml gives units = 'm/s2' but the file gives column 'A1' in 'g'" in err, err


def test_skip_header_units_when_the_file_is_wrong(tmp_path):
    folder = _two_loggers(tmp_path, pp_header="time,P1 [Pa]", skip_checks=["header_units"])
    _, raw = ingest(folder)
    assert float(raw.pore_pressure.sel(sensor="P1").sel(time=1.0)) == pytest.approx(RHO_G * 0.22, rel=1e-6)


def test_an_unknown_skip_check_is_refused(tmp_path, capsys):
    folder = _two_loggers(tmp_path, skip_checks=["units"])
    err = _refused(folder, tmp_path, capsys)
    assert "[[sensors]] 'P1' skip_checks[0]" in err, err


# --- pore-pressure transducers at rest -------------------------------------------------------------------

@pytest.mark.parametrize("kpa_scale, units, factor", [(1.0, "Pa", "0.001×"), (10.0, "kPa", "10×")])
def test_at_rest_reading_units_off(tmp_path, capsys, kpa_scale, units, factor):
    folder = _two_loggers(tmp_path, pp_kpa_scale=kpa_scale, pp_units=units)
    err = _refused(folder, tmp_path, capsys, "process")
    assert "sensor 'P1': at rest (0 to 2 s) it reads" in err and "gives 2158 Pa" in err, err
    assert f"{factor} that: check its units and scale" in err and 'skip_checks = ["hydrostatic"]' in err, err


def test_skip_hydrostatic_when_the_reading_is_right(tmp_path, capsys):
    folder = _two_loggers(tmp_path, pp_kpa_scale=10.0, skip_checks=["hydrostatic"])
    ds = _silent_process(folder, tmp_path, capsys)
    assert float(ds.epwp.sel(sensor="P1").sel(time=5.0)) == pytest.approx(5000.0, rel=1e-3)


def test_a_few_per_cent_off_or_zeroed_is_accepted():
    from labtools.porepressure import units_factor
    assert units_factor(2158 * 1.05, 2158) == 0 and units_factor(1.0, 2158) == 0 and units_factor(-3.0, 2158) == 0
    assert units_factor(2.158, 2158) == -3 and units_factor(21580 * 1.3, 2158) == 1


def test_a_transducer_above_the_surface_is_warned_of(tmp_path, capsys):
    folder = _two_loggers(tmp_path, pp_z=0.41)  # surface at 0.4 m, water at 0.42 m
    out = tmp_path / "processed.nc"
    assert main(["process", str(folder), "--out", str(out), "--quiet"]) == 0
    err = capsys.readouterr().err
    assert err == ("pipeline process: warning: " + str(folder / "test.toml") + ": sensor 'P1' (z_m = 0.41 m) is at "
                   "or above the soil surface (z = 0.4 m there): no effective stress, so its r_u is NaN\n"), err
    with xr.open_dataset(out) as ds:
        assert np.isnan(ds.r_u.sel(sensor="P1")).all()
    rec, raw = ingest(folder)
    with pytest.warns(InputWarning, match="sensor 'P1'"):
        derive(raw, rec)


# --- two loggers written as they would be, the right numbers, nothing said ---------------------------------

def test_two_loggers_units_rows_brackets_ms_and_volts(tmp_path, capsys):
    """Logger A: seconds, a units row, accelerometer in g and LVDT in volts. Logger B: `t [ms]`, bracketed
    names. r_u and settlement come out as written, and nothing is printed."""
    folder = tmp_path / "rec"
    sensors = [
        sensor("A1", "accelerometer", "a.csv", column="A1", units="g", x=0.25, z=0.1),
        sensor("L1", "lvdt", "a.csv", column="L1", units="V", scale=0.005, offset=-0.025, x=0.25, z=0.4),
        sensor("P1", "pore_pressure", "b.txt", column="PPT1", units="kPa", x=0.25, z=0.2),
    ]
    tank_folder(folder, sensors, motion=MOTION)
    with (folder / "test.toml").open("a") as fh:
        fh.write("\n" + toml_text({"files": {"b.txt": {"time_column": "t", "time_units": "ms"}}}))
    t = np.arange(5001) / 500.0
    settle_m = 0.01 * np.clip(t - 2.0, 0.0, 5.0) / 5.0   # 10 mm over the shaking
    volts = (settle_m + 0.025) / 0.005
    _text(folder / "a.csv", "time,A1,L1", np.column_stack([t, 0.05 * np.sin(2 * np.pi * 2 * t) * (t > 2), volts]),
          units_row="s,g,V")
    tb = np.arange(1001) / 100.0
    u_kpa = RHO_G * 0.22 / 1e3 + 0.8 * np.clip(tb - 2.0, 0.0, 1.0)  # 0.8 kPa excess from 3 s
    _text(folder / "b.txt", "t [ms]\tPPT1 [kPa]", np.column_stack([tb * 1000.0, u_kpa]), sep="\t")
    ds = _silent_process(folder, tmp_path, capsys)
    assert float(ds.settlement.sel(time=9.0)) == pytest.approx(0.01, abs=1e-6)
    s0 = float(ds.sigma_v0_eff.sel(sensor="P1"))
    assert float(ds.r_u.sel(sensor="P1").sel(time=5.0)) == pytest.approx(800.0 / s0, rel=1e-3)
    assert float(ds.acceleration.sel(sensor="A1").max()) == pytest.approx(0.05 * 9.80665, rel=1e-2)


def test_the_example_goes_through_process_silently(tmp_path, capsys):
    example = Path(__file__).resolve().parents[2] / "examples" / "quick_tank_small"
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ds = _silent_process(example, tmp_path, capsys)
    assert ds.settlement.isel(time=-1) == pytest.approx(0.030, abs=0.003)


def test_a_motion_record_in_milliseconds(tmp_path):
    folder = tmp_path / "rec"
    tank_folder(folder, [sensor("A1", "accelerometer", "acc.csv")],
                motion={"kind": "record", "file": "motion.csv", "column": "disp"})
    t = np.arange(2001) / 200.0
    _text(folder / "acc.csv", "time,A1", np.column_stack([t, 0.1 * np.sin(2 * np.pi * t)]))
    _text(folder / "motion.csv", "time,disp [mm]", np.column_stack([t * 1000.0, 5.0 * np.sin(2 * np.pi * t)]))
    with pytest.raises(InputError, match=r'motion.csv: its time spans 10000 s .* set \[files."motion.csv"\] time_units = "ms"'):
        ingest(folder)
    with (folder / "test.toml").open("a") as fh:
        fh.write("\n" + toml_text({"files": {"motion.csv": {"time_units": "ms"}}}))
    _, raw = ingest(folder)
    np.testing.assert_allclose(raw.motion_displacement.values, 5e-3 * np.sin(2 * np.pi * raw.time.values), atol=1e-9)
    (folder / "motion.csv").write_text((folder / "motion.csv").read_text().replace("disp [mm]", "disp [m]"))
    with pytest.raises(InputError, match=r"\[motion\] column 'disp' is in 'm' by the file: a motion record is displacement in mm"):
        ingest(folder)
