"""The small file beside an SSP that holds what SSP cannot express: input signals and the variables to record.

Format (YAML), for `system.ssp` by default `system.signals.yaml`:

    # phd-cosim signals file
    signals:                      # input 'component.variable' -> signal (see cosim.master.signals for the kinds)
      ctrl.q_des: {kind: step, time: 0.5, after: 1.0}
      plant.tau_dist: {kind: chirp, amplitude: 4.0, omega0: 4.0, omega1: 40.0, duration: 10.0}
    record: [plant.q, ctrl.tau]   # optional; default every Real output
    experiment: {step: 0.001}     # optional; what SSP 1.0 cannot say (keys as in the system file)
"""
from __future__ import annotations

import os
from pathlib import Path

import yaml

from cosim.platform.output_files import output_file
from cosim.master.signals import signal_from_dict, signal_to_dict
from cosim.formats.signals_schema import SignalsFileError, check_signals_data
from cosim.formats.yaml_files import load_yaml_file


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


def write_signals_file(path, signals: dict, record=(), experiment: dict | None = None) -> Path:
    data = {"signals": {target: signal_to_dict(s) for target, s in signals.items()}}
    if record:
        data["record"] = list(record)
    if experiment:
        data["experiment"] = dict(experiment)
    with output_file(path, "w") as f:
        f.write("# phd-cosim signals file: input signals and recorded variables for the SSP beside it\n"
                + yaml.safe_dump(data, sort_keys=False))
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
        if not isinstance(spec, dict):
            raise ValueError(f"{path}: signal for {target} must be a mapping with a 'kind'")
        try:
            signals[target] = signal_from_dict(spec, base_dir=path.parent, allow_outside=allow_outside_paths)
        except (ValueError, OSError) as error:
            raise ValueError(f"{path}: signal for {target}: {error}") from None
    return signals, tuple(data.get("record") or ())
