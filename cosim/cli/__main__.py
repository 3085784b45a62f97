"""`python -m cosim.cli`: hold SIGINT/SIGTERM as flags from the first line on, then run the command."""
from cosim.platform.interrupts import hold_signals

hold_signals()

import sys  # noqa: E402

from cosim.cli.program import main  # noqa: E402

sys.exit(main())
