"""The `phd-cosim` command line: one module per subcommand over the library. `main` is imported on first call, so
`python -m cosim.cli` holds SIGINT/SIGTERM as flags before numpy and fmpy load."""
from __future__ import annotations

from typing import Sequence


def main(argv: Sequence[str] | None = None) -> int:
    """Run `phd-cosim ARGS` (argv None: the process's own arguments, and the process ends here). As a program,
    SIGINT/SIGTERM are held as flags before anything else is imported (a Ctrl-C while it starts is no traceback)."""
    if argv is None:
        from cosim.platform.interrupts import hold_signals

        hold_signals()
    from cosim.cli.program import main as run

    return run(argv)
