"""The signals file: the small file beside an SSP that holds what SSP cannot express (input signals, the variables
to record, the step), and its reader.

Format (YAML), for `system.ssp` by default `system.signals.yaml`:

    # phd-cosim signals file
    signals:                      # input 'component.variable' -> signal (see cosim.master.signals for the kinds)
      ctrl.q_des: {kind: step, time: 0.5, after: 1.0}
      plant.tau_dist: {kind: chirp, amplitude: 4.0, omega0: 4.0, omega1: 40.0, duration: 10.0}
    record: [plant.q, ctrl.tau]   # optional; default every output
    experiment: {step: 0.001}     # optional; what SSP 1.0 cannot say (keys as in the system file)

Every signal kind's fields are typed and ranged (a discriminated union on `kind`, cosim.formats.signals_schema),
unknown keys are refused with close candidates, in one line naming the file and the key path; a file that the plain
look of cosim.formats.plainly_valid passes is read without pydantic. Numbers are finite [SI units of the input]; a
ramp that never ends leaves its duration out.
"""
from __future__ import annotations

import math
import os
from pathlib import Path

import yaml

from cosim.formats.experiment_defaults import Experiment
from cosim.formats.plainly_valid import MAX_TABLE_POINTS, plainly_valid_signals_file, qualified  # noqa: F401
from cosim.formats.yaml_files import load_yaml_file
from cosim.master.signals import signal_from_dict, signal_to_dict
from cosim.platform.tool_files import output_file

SCHEMA_NAMES = ("Signal", "SignalsFile", "KINDS", "Constant", "Step", "Ramp", "Sine", "Chirp", "Table")


class SignalsFileError(ValueError):
    """A signals file cannot be used; the message is one line naming the file and the key."""


def __getattr__(name):
    """The schema's names (cosim.formats.signals_schema), loaded with pydantic where first asked for."""
    if name in SCHEMA_NAMES:
        from cosim.formats import signals_schema

        return getattr(signals_schema, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def check_signals_data(data, where: str) -> None:
    """SignalsFileError for the first problem of a loaded signals file (None: an empty file), in the schema's words;
    a file the plain look passes (cosim.formats.plainly_valid) needs no schema."""
    if data is not None and not plainly_valid_signals_file(data):
        from cosim.formats.schema_errors import validated
        from cosim.formats.signals_schema import SignalsFile

        validated(SignalsFile, data, where, SignalsFileError)


def signals_file_for(ssp_path) -> Path:
    """The default signals file beside an SSP: X.ssp -> X.signals.yaml."""
    ssp_path = Path(ssp_path)
    return ssp_path.with_name(ssp_path.stem + ".signals.yaml")


def default_signals_file(ssp_path, allow_outside_paths: bool = False) -> Path | None:
    """The signals file loaded automatically beside an SSP, None when there is none. It came with the SSP, so it
    must be a regular file in the SSP's folder: a symbolic link out of it is refused unless allow_outside_paths."""
    path = signals_file_for(ssp_path)
    if not os.path.lexists(path):
        return None
    folder = Path(ssp_path).resolve().parent
    if not allow_outside_paths and not path.resolve().is_relative_to(folder):
        raise ValueError(f"{path}: the signals file beside the SSP leads outside its folder {folder} (a symbolic "
                         "link?); it is not read (--allow-outside-paths allows it)")
    if not path.is_file():
        raise ValueError(f"{path}: the signals file beside the SSP is not a regular file")
    return path


def _written(data: dict) -> dict:
    """A signal's data as a file holds it: a ramp that never ends (duration inf) without its duration."""
    if data.get("duration") == math.inf:
        data = {k: v for k, v in data.items() if k != "duration"}
    return data


SIGNALS_FILE_HEADER = "# phd-cosim signals file: input signals and recorded variables for the SSP beside it\n"


def check_signals_file_target(path) -> None:
    """The signals file beside an SSP is written only as a regular file of its own: a symbolic link there (planted,
    or left) is never followed, nor a device or folder written; ValueError names the path."""
    path = Path(path)
    if path.is_symlink():
        raise ValueError(f"{path}: is a symbolic link; the signals file beside the SSP is written as a file of its "
                         "own, never through a link: remove it or choose another --out")
    if path.exists() and not path.is_file():
        raise ValueError(f"{path}: exists and is not a regular file; remove it or choose another --out")


def remove_stale_signals_file(path) -> bool:
    """Remove a signals file this tool wrote earlier beside an SSP that now needs none (simulate would load it
    with the new SSP); True when one was removed. Anything else at the path is left as it is."""
    path = Path(path)
    if path.is_symlink() or not path.is_file():
        return False
    with open(path, "rb") as f:
        if f.read(len(SIGNALS_FILE_HEADER)) != SIGNALS_FILE_HEADER.encode():
            return False
    path.unlink()
    return True


def write_signals_file(path, signals: dict, record=(), experiment: dict | None = None) -> Path:
    """Write the signals file (see check_signals_file_target: never through a symbolic link)."""
    check_signals_file_target(path)
    data = {"signals": {target: _written(signal_to_dict(s)) for target, s in signals.items()}}
    if record:
        data["record"] = list(record)
    if experiment:
        data["experiment"] = dict(experiment)
    with output_file(path, "w") as f:
        f.write(SIGNALS_FILE_HEADER + yaml.safe_dump(data, sort_keys=False))
    return Path(path)


def read_signals_file(path, allow_outside_paths: bool = False) -> tuple[dict, tuple]:
    """(signals, record) from the file; a table's CSV path is relative to the file's folder and must stay in it
    (or below) unless allow_outside_paths (the user's explicit choice)."""
    path = Path(path)
    data = load_yaml_file(path, SignalsFileError)
    check_signals_data(data, str(path))  # types, ranges and keys of every signal, before anything runs
    data = data or {}
    signals = {}
    for target, spec in (data.get("signals") or {}).items():
        try:
            signals[target] = signal_from_dict(spec, base_dir=path.parent, allow_outside=allow_outside_paths)
        except (ValueError, OSError) as error:
            raise ValueError(f"{path}: signal for {target}: {error}") from None
    return signals, tuple(data.get("record") or ())


def signals_file_experiment(path):
    """The `experiment` mapping of a signals file (keys as in the system file) as an Experiment, empty when
    absent."""
    path = Path(path)
    data = load_yaml_file(path, SignalsFileError)
    check_signals_data(data, str(path))
    return Experiment(**((data or {}).get("experiment") or {}))
