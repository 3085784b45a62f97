"""Which FMUs a host of `check --host` can run, decided from their model descriptions before the host loads any:
a host that cannot run one gets a skipped verdict with one line naming the host, the FMU and why, never a false
pass and never a crash of the check (libcosimpy segfaulted loading an FMI 3.0 FMU; ecospy 0.7.2 segfaults on an FMU
that refuses its instantiation). Measured here with ecospy 0.7.2 and libcosimpy 0.0.6 (README "Which FMI 3.0 FMU to
drop where")."""
from __future__ import annotations

from pathlib import Path


class HostCannotRun(Exception):
    """The host cannot run one of the system's FMUs; the message is the one line that says which and why."""


def _clocks(md) -> list[str]:
    return [v.name for v in md.modelVariables if v.type == "Clock"]


def refusal(host: str, component: str, fmu) -> str | None:
    """One line why `host` cannot run the FMU `fmu` of component `component`, or None when it can."""
    from cosim.platform.model_description import read_model_description

    if host == "master":
        return None
    md = read_model_description(str(fmu))
    name = Path(fmu).name
    if not md.fmiVersion.startswith("3."):
        return None
    if host == "libcosim":
        return (f"host libcosim skipped: {name} (component {component}) is an FMI 3.0 FMU; libcosim (libcosimpy) "
                f"runs FMI 1.0 and 2.0 only and crashed the process loading an FMI 3.0 FMU, so it is not loaded")
    clocks = _clocks(md)
    if host == "ecos" and clocks:
        return (f"host ecos skipped: {name} (component {component}) is a clocked FMI 3.0 FMU (clock "
                f"{', '.join(clocks)}); ecos instantiates FMI 3.0 co-simulation with eventModeUsed = false and never "
                f"activates a clock, so its clocked outputs would never be computed (an FMU that refuses "
                f"eventModeUsed = false, as {name} does, crashes ecos), so it is not loaded")
    return None


def check_host_can_run(host: str, system) -> None:
    """HostCannotRun for the first component of `system` that `host` cannot run."""
    for c in system.components:
        why = refusal(host, c.name, c.fmu)
        if why is not None:
            raise HostCannotRun(why)
