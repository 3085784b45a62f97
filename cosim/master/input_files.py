"""The files a system reads when it runs: its components' FMUs and the CSV files of its table signals. An output
of the command that runs it may be none of them (cosim.platform.output_path.check_not_an_input)."""
from __future__ import annotations

from pathlib import Path


def system_input_files(system) -> list[Path]:
    """Every FMU file of `system`'s components and every CSV file its table signals were read from."""
    files = [Path(c.fmu) for c in system.components]
    if not system.signals:
        return files
    from cosim.master.signals import Table  # loaded where a run has signals

    files += [s.source for s in system.signals.values() if isinstance(s, Table) and s.source is not None]
    return files
