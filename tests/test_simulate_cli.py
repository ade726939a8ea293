"""``pipeline simulate`` end to end on a tiny scene: exit codes, outputs, one-line errors."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
import xarray as xr

import sph.run as run_mod
from pipelines.cli import main
from sph.integrate import Diverged

TINY = Path(__file__).resolve().parent / "data" / "scenes" / "tiny_dam.toml"


def test_simulate_writes_sim_nc_and_prints_a_summary(tmp_path, capsys):
    out = tmp_path / "sim.nc"
    code = main(["simulate", str(TINY), "--out", str(out), "--quiet", "--t-end", "0.04", "--snapshot-dt", "0.01",
                 "--dx", "0.025", "--threads", "1", "--vtk", str(tmp_path / "vtk")])
    assert code == 0
    with xr.open_dataset(out) as ds:
        assert ds.sizes["time"] == 5 and ds.attrs["dx"] == 0.025 and ds.attrs["t_end"] == 0.04
        n = ds.sizes["particle"]
    text = capsys.readouterr().out
    assert f"{n} particles" in text and "steps" in text and "wall time" in text and "limit" in text
    assert (tmp_path / "vtk" / "sim.pvd").is_file()


@pytest.mark.parametrize(
    "edit, args, message",
    [
        (("dx_m = 0.02", "dx_m = -1"), [], "[resolution] dx_m: Input should be greater than 0"),
        (("[run]", "[run]\nt_end = 1"), [], "[run] t_end: unknown key"),
        (("t_end_s", "t_ned_s"), [], "[run] t_ned_s: unknown key (did you mean 't_end_s'?)"),
        (("[water]", "[watre]"), [], "watre: unknown table (did you mean [water]?)"),
        (None, ["--dx", "abc"], "--dx: expected a number, got 'abc'"),
        (None, ["--t-end", "0"], "--t-end: must be positive"),
        (None, ["--resume"], "--resume: no checkpoint"),
    ],
)
def test_bad_input_exits_2_with_one_line_and_no_output(tmp_path, capsys, edit, args, message):
    scene = tmp_path / "scene.toml"
    text = TINY.read_text()
    scene.write_text(text.replace(*edit) if edit else text)
    out = tmp_path / "sim.nc"
    assert main(["simulate", str(scene), "--out", str(out), "--quiet", *args]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and message in err, err
    assert not out.exists() and not run_mod.partial_path(out).exists()


def test_diverged_run_exits_1_without_sim_nc(tmp_path, capsys, monkeypatch):
    real = run_mod.make_simulation

    def exploding(setup, threads=None):
        sim = real(setup, threads)

        def advance_to(t, **kw):
            raise Diverged(f"NaN/inf in the water rates at t = {t:g} s, step 1")

        sim.advance_to = advance_to
        return sim

    monkeypatch.setattr(run_mod, "make_simulation", exploding)
    out = tmp_path / "sim.nc"
    assert main(["simulate", str(TINY), "--out", str(out), "--quiet"]) == 1
    err = capsys.readouterr().err
    assert "diverged" in err and "Traceback" not in err
    assert not out.exists()


def test_console_script_bad_scene_is_one_line(tmp_path):
    scene = tmp_path / "scene.toml"
    scene.write_text(TINY.read_text().replace('kind = "water"', 'kind = "water"\ncolour = "blue"'))
    r = subprocess.run([sys.executable, "-m", "pipelines.cli", "simulate", str(scene), "--out", str(tmp_path / "s.nc")],
                       capture_output=True, text=True)
    assert r.returncode == 2
    assert r.stderr.strip().count("\n") == 0 and "[[bodies]] #1 colour: unknown key" in r.stderr
    assert not (tmp_path / "s.nc").exists()


def test_interrupted_run_resumes_from_its_checkpoint(tmp_path, capsys, monkeypatch):
    out = tmp_path / "sim.nc"
    real = run_mod.make_simulation

    def interrupted(setup, threads=None):
        sim = real(setup, threads)
        advance, calls = sim.advance_to, []

        def advance_to(t, **kw):
            calls.append(t)
            if len(calls) == 3:
                raise KeyboardInterrupt
            return advance(t, **kw)

        sim.advance_to = advance_to
        return sim

    with monkeypatch.context() as m:
        m.setattr(run_mod, "make_simulation", interrupted)
        assert main(["simulate", str(TINY), "--out", str(out), "--quiet", "--checkpoint-every", "1e-9"]) == 130
    assert not out.exists() and run_mod.checkpoint_path(out).is_file()
    assert main(["simulate", str(TINY), "--out", str(out), "--quiet", "--resume"]) == 0
    assert "resumed from a checkpoint" in capsys.readouterr().out
    with xr.open_dataset(out) as ds:
        assert ds.sizes["time"] == 6


RECORD = '\n[motion]\nkind = "record"\nfile = "motion.csv"\ncolumn = "disp_mm"\n'


@pytest.mark.parametrize(
    "record, key, says",
    [
        (None, "file", "not found"),
        ("", "file", "cannot read it as CSV (No columns to parse from file)"),
        ("time,disp_mm\n0,0\n1,1,1\n", "file", "cannot read it as CSV (Error tokenizing data"),
        ("t,disp_mm\n0,0\n1,1\n", "file", "column 'time' not found (columns: t, disp_mm)"),
        ("time,x_mm\n0,0\n1,1\n", "column", "column 'disp_mm' not found (columns: time, x_mm)"),
        ("time,disp_mm\n0,0\n0.5,abc\n1,1\n", "column", "column 'disp_mm', data row 2: 'abc' is not a finite number"),
        ("time,disp_mm\n0,0\nhalf,1\n", "file", "column 'time', data row 2: 'half' is not a finite number"),
        ("time,disp_mm\n0,0\n0.5,nan\n1,1\n", "column", "column 'disp_mm', data row 2: 'nan' is not a finite number"),
        ("time,disp_mm\n0,0\n0.5,\n1,1\n", "column", "column 'disp_mm', data row 2: empty"),
        ("time,disp_mm\n0,0\n1,1\n1,2\n", "file", "column 'time' must increase strictly, but data row 3 (t = 1 s) follows t = 1 s"),
        ("# one sample\ntime,disp_mm\n0,0\n", "file", "1 data row(s); a motion record needs at least two samples"),
    ],
)
def test_bad_motion_record_names_the_motion_key_and_the_file(tmp_path, capsys, record, key, says):
    """Every failure of a [motion] record is one line naming [motion] file or column and the record's path."""
    scene = tmp_path / "scene.toml"
    scene.write_text(TINY.read_text() + RECORD)
    if record is not None:
        (tmp_path / "motion.csv").write_text(record)
    out = tmp_path / "sim.nc"
    assert main(["simulate", str(scene), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    assert f"{scene}: [motion] {key}: {tmp_path / 'motion.csv'}: {says}" in err, err
    assert not out.exists() and not run_mod.partial_path(out).exists()


def test_a_body_the_lattice_cannot_fill_is_noted_once_even_when_quiet(tmp_path, capsys):
    """The note is about the user's input, so --quiet (which silences progress) keeps it."""
    scene = tmp_path / "scene.toml"
    scene.write_text(TINY.read_text().replace("rectangle = [0.0, 0.0, 0.1, 0.2]", "rectangle = [0.0, 0.0, 0.115, 0.2]"))
    out = tmp_path / "sim.nc"
    assert main(["simulate", str(scene), "--out", str(out), "--quiet", "--t-end", "0.01", "--snapshot-dt", "0.01"]) == 0
    assert capsys.readouterr().err == (
        f"pipeline simulate: note: {scene}: [[bodies]] #1 rectangle: filled x 0 to 0.12 m, z 0 to 0.2 m of the "
        "declared x 0 to 0.115 m, z 0 to 0.2 m (particle spacing dx = 0.02 m)\n")
    assert out.is_file()


def test_progress_is_plain_lines_when_stderr_is_no_terminal_and_a_bar_on_one(tmp_path, capsys, monkeypatch):
    """Not a terminal (capsys): a line at the start, every 5 % of the simulated time (between snapshots too) and
    at the end; a terminal: the tqdm bar; --quiet: nothing."""
    argv = ["simulate", str(TINY), "--out", str(tmp_path / "sim.nc"), "--t-end", "0.04", "--snapshot-dt", "0.04"]
    assert main(argv) == 0
    lines = capsys.readouterr().err.splitlines()
    percent = [int(line.split("%")[0].removeprefix("tiny_dam: ")) for line in lines]
    assert [p // 5 for p in percent] == list(range(21)) and percent[-1] == 100, lines  # the first step past each 5 %
    steps = [int(line.split(", ")[1].split()[0]) for line in lines]
    assert steps[0] == 0 and steps == sorted(steps) and steps[-1] > 20
    assert all(" steps, " in line and " elapsed, " in line for line in lines)
    assert "(t = 0 of 0.04 s)" in lines[0] and lines[0].endswith("ETA unknown")
    assert "ETA " in lines[10] and "(t = 0.04 of 0.04 s)" in lines[-1] and lines[-1].endswith("done")

    assert main(argv + ["--quiet"]) == 0
    assert capsys.readouterr().err == ""
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True, raising=False)
    assert main(argv) == 0
    err = capsys.readouterr().err
    assert "s simulated" in err and "\r" in err and "% simulated (t =" not in err, err
