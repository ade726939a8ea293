"""``pipeline process RECORDING_DIR --out processed.nc``: ingest, track (when a video is declared), derive.

Model tests give the contract §3 processed dataset, element tests the §2a one; written atomically.
"""
from __future__ import annotations

from pathlib import Path

from data_schemas.errors import InputError
from pipelines.verbs._args import positive

NAME = "process"
HELP = "ingest + track (when [video] is declared) + derived quantities: processed.nc (contract section 3)"


def add_arguments(p) -> None:
    from pipelines.verbs import ingest

    ingest.add_arguments(p, out="processed.nc")
    p.add_argument("--threshold", type=positive, metavar="R", help="r_u at which the soil counts as liquefied (default 0.95)")
    p.add_argument("--highpass-hz", dest="highpass_hz", type=positive, metavar="HZ",
                   help="band-pass high-pass corner for the accelerations (default: from the motion)")
    p.add_argument("--lowpass-hz", dest="lowpass_hz", type=positive, metavar="HZ",
                   help="band-pass low-pass corner for the accelerations (default: from the motion)")
    p.add_argument("--order", type=int, choices=(1, 2), help="Zeghal & Elgamal stress-strain order (default 2)")
    p.add_argument("--cycle-split", dest="cycle_split", choices=("strain_reversal", "stress_zero"),
                   help="how loading cycles are split for the energy per cycle (default strain_reversal)")


#: options of ``derive`` (model tests) and ``derive_element`` (element tests) the CLI passes on
TANK_OPTIONS = ("threshold", "highpass_hz", "lowpass_hz", "order", "cycle_split")
ELEMENT_OPTIONS = ("threshold", "cycle_split")


def process(folder: str | Path, rate_hz: float | None = None, progress: bool = False, stages=None, **options):
    """The processed Dataset of a recording folder: ingest → track → derive (one call from Python).

    ``options`` go to ``labtools.derive.derive`` (or ``derive_element``); None values are dropped;
    ``stages`` is a caller's ``pipelines.progress.Stages`` bar to tick (else one of its own when ``progress``).
    """
    from labtools.ingest import ingest
    from pipelines.progress import Stages

    options = {k: v for k, v in options.items() if v is not None}
    own = stages is None
    stages = Stages(progress, "process", 3) if own else stages
    progress = stages.bar is not None  # the tracker's frame bar goes with the stage bar
    try:
        rec, raw = ingest(folder, rate_hz=rate_hz)
        stages.done("ingest")
        if rec.is_element or rec.video is None:
            stages.skip()  # nothing to track
        if rec.is_element:
            from labtools.derive import derive_element

            extra = sorted(set(options) - set(ELEMENT_OPTIONS))
            if extra:
                raise InputError(f"{rec.path('test.toml')}: {extra[0]} applies to model tests, not to a {rec.test.kind} test")
            out = derive_element(raw, rec, **options)
        else:
            tracks = None
            if rec.video is not None:
                from labtools.tracking import track

                tracks = track(rec, progress=progress)
                stages.done("track")
                if "time" not in raw.coords:  # a video-only test: the frames are the time axis
                    raw = _frame_axis(raw, tracks)
            from labtools.derive import derive

            out = derive(raw, rec, tracks, **options)
        stages.done("derive")
        return out
    finally:
        if own:
            stages.close()


def _frame_axis(raw, tracks):
    """The raw dataset of a test without sensors, on the video's frame times."""
    from data_schemas.variables import attrs

    t = tracks["time"].values
    raw = raw.assign_coords(time=("time", t, attrs("time")))
    raw.attrs["sampling_rate_hz"] = float(f"{(t.size - 1) / (t[-1] - t[0]):.10g}")
    return raw


def run(args) -> None:
    from pipelines.atomic import check_target, write_dataset
    from pipelines.progress import Stages, show_progress

    check_target(args.out)
    with Stages(show_progress(args), "process", 4) as stages:
        ds = process(args.recording, rate_hz=args.rate_hz, stages=stages, **{k: getattr(args, k) for k in TANK_OPTIONS})
        write_dataset(ds, args.out)
        stages.done("write")
