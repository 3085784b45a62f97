"""Where a sweep runs: an existing dask scheduler, its address checked for form and connected to with every stage
bounded in time, or a local cluster on 127.0.0.1 of a capped size. Bad input raises ClusterInputError (exit 2), a
cluster that cannot be used raises ClusterUnusableError (exit 1); both carry one line naming the address."""
from __future__ import annotations

import contextlib
import math
import os
import re
import socket
import struct
import threading
import time

from cosim.platform.number_text import integer_from_text, number_from_text

SCHEMES = ("tcp", "tls", "inproc", "ucx", "ws", "wss")
CONNECT_SECONDS = 5.0  # each stage: the TCP connection, the scheduler's handshake, dask's Client
WAIT_ENV = "PHD_COSIM_SWEEP_WAIT_SECONDS"  # how long --scheduler waits for its workers (s), default 60
WAIT_SECONDS = 60.0
STALL_VARIABLE = "PHD_COSIM_SWEEP_STALL_SECONDS"  # how long a sweep waits for any task to finish (s), default 120
STALL_SECONDS = 120.0  # (or 10 times the longest task in flight): then the sweep fails, its rows kept
# A local worker is a process (65 MB RSS idle, more with FMUs loaded) running CPU-bound runs: beyond a few per
# core they only add memory and context switches, and a mistyped count would fork thousands.
WORKERS_PER_CORE = 4
_HANDSHAKE_LIMIT = 1 << 16  # bytes: a dask handshake is ~100; an HTTP reply read as a length is ~10^18
_TCP_LIKE = ("tcp", "tls", "ws", "wss", "ucx")
_HOST_PORT = re.compile(r"^(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9_.\-]+)(?::([0-9]+))?/?$")


class ClusterInputError(ValueError):
    """A scheduler address or worker count that is wrong in form (bad input, exit 2)."""


class ClusterUnusableError(RuntimeError):
    """The scheduler cannot be reached, is not a dask scheduler, or lacks workers (run failed, exit 1)."""


class SweepStalledError(ClusterUnusableError):
    """The cluster finished no task for too long (its workers died, or hang): the rows done are kept (exit 1)."""


def scheduler_address(option: str | None) -> tuple[str, str] | None:
    """(address, where it came from) of --scheduler, else of $DASK_SCHEDULER_ADDRESS, else None; checked."""
    if option is not None:
        return check_address(option, "--scheduler"), "--scheduler"
    text = os.environ.get("DASK_SCHEDULER_ADDRESS")
    if text is None or not text.strip():
        return None
    return check_address(text, "DASK_SCHEDULER_ADDRESS"), "DASK_SCHEDULER_ADDRESS"


def check_address(text: str, where: str) -> str:
    """`text` is SCHEME://HOST:PORT (SCHEME one of SCHEMES, PORT 1-65535; inproc://anything); returns it."""
    allowed = f"expected SCHEME://HOST:PORT with SCHEME one of {', '.join(SCHEMES)} and PORT 1-65535, " \
              "e.g. tcp://10.0.0.5:8786"
    scheme, separator, rest = text.partition("://")
    if not separator or scheme not in SCHEMES:
        raise ClusterInputError(f"{where} {text!r}: {allowed}")
    if scheme == "inproc":
        if not rest or any(c.isspace() for c in rest):
            raise ClusterInputError(f"{where} {text!r}: {allowed}")
        return text
    match = _HOST_PORT.match(rest)
    if not match:
        raise ClusterInputError(f"{where} {text!r}: {allowed}")
    if match.group(2) is None:
        raise ClusterInputError(f"{where} {text!r}: no port; {allowed}")
    port = integer_from_text(match.group(2))  # the one number reader: ASCII digits only
    if not 1 <= port <= 65535:
        raise ClusterInputError(f"{where} {text!r}: port {port} is not in 1-65535")
    return text


def check_workers(workers: int | None, remote: bool, dashboard: bool = False) -> None:
    """--workers: at least 1; for a local cluster at most WORKERS_PER_CORE x the cores. --dashboard: a local
    cluster's only (an existing scheduler's dashboard is set where it is started)."""
    if dashboard and remote:
        raise ClusterInputError("--dashboard serves a local cluster's dashboard; an existing scheduler serves its "
                                "own (dask scheduler --dashboard-address), so it cannot be combined with "
                                "--scheduler or DASK_SCHEDULER_ADDRESS")
    if workers is None:
        return
    if workers < 1:
        raise ClusterInputError(f"--workers {workers}: must be an integer >= 1")
    cores = os.cpu_count() or 1
    if not remote and workers > WORKERS_PER_CORE * cores:
        raise ClusterInputError(f"--workers {workers}: a local cluster takes at most {WORKERS_PER_CORE} worker "
                                f"processes per core, {WORKERS_PER_CORE * cores} on these {cores} cores (more "
                                "only add memory and context switches); use --scheduler for a bigger cluster")


def wait_seconds() -> float:
    """$PHD_COSIM_SWEEP_WAIT_SECONDS (> 0, finite), default WAIT_SECONDS."""
    return _seconds_from(WAIT_ENV, WAIT_SECONDS)


def stall_seconds() -> float:
    """$PHD_COSIM_SWEEP_STALL_SECONDS (> 0, finite), default STALL_SECONDS."""
    return _seconds_from(STALL_VARIABLE, STALL_SECONDS)


def _seconds_from(variable: str, default: float) -> float:
    """The environment variable's number of seconds (> 0, finite), `default` when unset or blank; ClusterInputError
    names the variable and its text otherwise."""
    text = os.environ.get(variable)
    if text is None or not text.strip():
        return default
    try:
        value = number_from_text(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise ClusterInputError(f"{variable}={text!r}: must be a number of seconds > 0")
    return value


def _host_port(address: str) -> tuple[str, int]:
    match = _HOST_PORT.match(address.partition("://")[2])
    return match.group(1).strip("[]"), integer_from_text(match.group(2))


def probe(address: str, where: str, seconds: float = CONNECT_SECONDS) -> None:
    """Raise ClusterUnusableError unless something at `address` accepts a TCP connection within `seconds` and,
    for tcp://, sends a dask handshake (a dask server writes one as soon as it accepts) within `seconds`."""
    scheme = address.partition("://")[0]
    if scheme not in _TCP_LIKE or scheme == "ucx":
        return
    host, port = _host_port(address)
    name = f"{where} {address}"
    try:
        connection = socket.create_connection((host, port), timeout=seconds)
    except socket.gaierror as error:
        raise ClusterUnusableError(f"{name}: unknown host {host!r} ({error.strerror})") from None
    except ConnectionRefusedError:
        raise ClusterUnusableError(f"{name}: connection refused (no dask scheduler listens on port {port})") \
            from None
    except (socket.timeout, TimeoutError):
        raise ClusterUnusableError(f"{name}: no answer to the TCP connection within {seconds:g} s") from None
    except OSError as error:
        raise ClusterUnusableError(f"{name}: cannot connect: {error.strerror or error}") from None
    with connection:
        if scheme != "tcp":
            return  # tls / ws(s) speak their own protocol first; dask's Client is bounded in time below
        deadline = time.monotonic() + seconds
        head = _read(connection, 8, deadline)
        not_dask = f"{name}: answers, but not as a dask scheduler"
        if head is None:
            raise ClusterUnusableError(f"{name}: accepted the connection but sent no dask handshake within "
                                       f"{seconds:g} s: not a dask scheduler (the dashboard's port, 8787?)")
        if len(head) < 8:
            raise ClusterUnusableError(f"{not_dask} (it closed the connection after {len(head)} bytes)")
        (length,) = struct.unpack("<Q", head)
        if not 16 <= length <= _HANDSHAKE_LIMIT:
            shown = head.decode("latin-1").encode("unicode_escape").decode()
            raise ClusterUnusableError(f"{not_dask} (it sent {shown!r}...)")
        body = _read(connection, length, deadline)
        if body is None or len(body) < length or not _is_frames(body):
            raise ClusterUnusableError(f"{not_dask} (a malformed or incomplete handshake)")


def _read(connection: socket.socket, count: int, deadline: float) -> bytes | None:
    """Up to `count` bytes before `deadline` (fewer if the peer closes); None if nothing came in time."""
    data = b""
    while len(data) < count:
        left = deadline - time.monotonic()
        if left <= 0:
            return data or None
        connection.settimeout(left)
        try:
            chunk = connection.recv(count - len(data))
        except (socket.timeout, TimeoutError):
            return data or None
        except OSError:
            return data
        if not chunk:
            return data
        data += chunk
    return data


def _is_frames(body: bytes) -> bool:
    """dask's frame layout: a count n, n lengths, then the frames, all lengths little-endian uint64."""
    (count,) = struct.unpack_from("<Q", body)
    if not 1 <= count <= 64 or len(body) < 8 * (count + 1):
        return False
    lengths = struct.unpack_from(f"<{count}Q", body, 8)
    return 8 * (count + 1) + sum(lengths) == len(body)


def connect(address: str, where: str, workers: int | None):
    """A dask Client to the scheduler at `address` with at least `workers` (default 1) workers: the probe, then the
    Client in a thread given CONNECT_SECONDS (dask's handshake has no timeout of its own), then the wait for the
    workers (wait_seconds()). Raises ClusterUnusableError with one line saying which stage failed."""
    wanted = workers or 1
    waiting = wait_seconds()
    probe(address, where)
    client = _client_within(address, where, CONNECT_SECONDS)
    try:
        client.wait_for_workers(wanted, timeout=waiting)
    except (TimeoutError, OSError):
        arrived = len(client.scheduler_info(n_workers=-1)["workers"])
        client.close()
        asked = f" (--workers {workers})" if workers else ""
        raise ClusterUnusableError(
            f"{where} {address}: reached the dask scheduler, but {arrived} of the {wanted} worker"
            f"{'s' if wanted != 1 else ''} needed{asked} joined within {waiting:g} s ({WAIT_ENV} sets the wait)") \
            from None
    except BaseException:
        client.close()
        raise
    return client


def _client_within(address: str, where: str, seconds: float):
    from distributed import Client

    result: dict = {}
    abandoned = threading.Event()

    def open_client() -> None:
        try:
            client = Client(address, timeout=seconds)
        except BaseException as error:  # noqa: BLE001 - reported by the caller
            result["error"] = error
            return
        if abandoned.is_set():
            with contextlib.suppress(Exception):
                client.close()
            return
        result["client"] = client

    thread = threading.Thread(target=open_client, name="phd-cosim-dask-connect", daemon=True)
    thread.start()
    thread.join(2 * seconds + 1)  # Client's own timeout, then the handshake it does not bound
    if thread.is_alive():
        abandoned.set()
        if "client" in result:  # finished just now
            return result["client"]
        raise ClusterUnusableError(f"{where} {address}: the dask connection did not complete within "
                                   f"{2 * seconds + 1:g} s")
    if "error" in result:
        error = result["error"]
        text = " ".join(f"{type(error).__name__}: {error}".split())
        hint = " (a dask worker's address, not its scheduler's?)" if "Worker." in text else ""
        raise ClusterUnusableError(f"{where} {address}: cannot connect to the dask scheduler: {text}{hint}")
    return result["client"]
