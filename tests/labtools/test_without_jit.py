"""The jitted labtools kernels read as plain Python too (NUMBA_DISABLE_JIT=1): the same checks pass.

Every ``numba.njit`` kernel of labtools is run uncompiled by these tests:
energy (``_reversals``, ``_upward_zero_crossings``, ``_cumulative_work``): all of test_energy.py;
signal (``_sweep``, ``_filtfilt_pair``, ``_load_row``, ``_load_pair``, ``_cumtrapz_row``, ``_emit``,
``_sosfiltfilt``, ``_integrate``, float32 records and the projected path included): all of test_signal.py;
tracking.camera (``_dark_centroid``) and tracking.lines (``_runs``, ``_centres``, ``_local_linear``):
their unit tests and three videos tracked end to end. Left out: test_memory_flat_in_video_length,
which tracks a long video (over a minute uncompiled) and checks memory, not answers.
"""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
TRACKING = [f"{HERE / 'test_tracking.py'}::{name}" for name in (
    "test_marker_centroid_is_subpixel",
    "test_line_centre_is_subpixel_and_hue_wraps",
    "test_local_linear_keeps_lines_and_averages_noise",
    "test_points_follow_known_field_mp4",
    "test_mjpg_heavier_noise_blur_and_shake",
    "test_line_hidden_then_back_and_same_colour_specks",
)]


def test_kernels_give_the_same_answers_without_jit():
    # about 20 s on one core
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    run = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-p", "no:xdist",
                          str(HERE / "test_energy.py"), str(HERE / "test_signal.py"), *TRACKING],
                         env=env, capture_output=True, text=True, timeout=240)
    assert run.returncode == 0, run.stdout[-2000:] + run.stderr[-2000:]
