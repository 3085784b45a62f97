"""`phd-cosim sweep --scheduler/--workers/--serial/--dashboard`: an address wrong in form is refused in one line
(exit 2) before any work; something at the address that is not a dask scheduler (silent, HTTP, refused) is
reported in one line within a bounded time (exit 1), and nothing is written to --out; a local cluster is capped
and serves no HTTP route without --dashboard; contradictory options are refused."""
import http.client
import http.server
import json
import os
import signal
import socket
import subprocess
import sys
import threading
import urllib.error
import urllib.request
from pathlib import Path

import pytest

from cosim.sweep.cluster import WORKERS_PER_CORE

ROOT = Path(__file__).resolve().parents[2]
SWEEP = """\
kind: sweep
name: tiny
system: standard_loop
simulation: {stop_time: 0.01, step: 0.001}
parameters: {grid: {step.target: [1.0, 2.0]}}
metrics: [final_error]
"""


def cli(tmp: Path, *args, env: dict | None = None, timeout: float = 120) -> tuple[int, str, str]:
    """Run phd-cosim in `tmp`; (exit code, stdout, stderr). A run still going after `timeout` is killed by PID and
    reported as a hang (None), its process group killed by the leader's PID."""
    (tmp / "tiny.yaml").write_text(SWEEP)
    environment = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]),
                   "TMPDIR": str(tmp), **(env or {})}
    process = subprocess.Popen([sys.executable, "-m", "cosim.cli", *map(str, args)], cwd=tmp, env=environment,
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        out, err = process.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(process.pid, signal.SIGKILL)  # its group: a hung local cluster's workers too
        process.communicate()
        return None, "", f"still running after {timeout} s"
    return process.returncode, out, err


def one_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    return lines[0]


@pytest.mark.parametrize("address, says", [
    ("tcp://127.0.0.1:99999", "port 99999 is not in 1-65535"),
    ("tcp://127.0.0.1:0", "port 0 is not in 1-65535"),
    ("tcp://127.0.0.1", "no port"),
    ("garbage", "SCHEME://HOST:PORT"),
    ("http://127.0.0.1:8786", "SCHEME one of tcp, tls"),
    ("tcp://:8786", "SCHEME://HOST:PORT"),
])
def test_a_scheduler_address_wrong_in_form_is_refused_in_one_line_before_any_work(tmp_path, address, says):
    code, _, err = cli(tmp_path, "sweep", "tiny.yaml", "--out", "out", "--scheduler", address)
    line = one_line(err)
    assert code == 2 and says in line and f"--scheduler {address!r}" in line, err
    assert not (tmp_path / "out").exists()


def test_a_bad_dask_scheduler_address_variable_is_named(tmp_path):
    code, _, err = cli(tmp_path, "sweep", "tiny.yaml", "--out", "out", env={"DASK_SCHEDULER_ADDRESS": "garbage"})
    assert code == 2 and "DASK_SCHEDULER_ADDRESS 'garbage'" in one_line(err), err
    assert not (tmp_path / "out").exists()


class Server:
    """A TCP server on 127.0.0.1 in a thread that is not a dask scheduler: `silent` accepts and never answers,
    `banner` sends an HTTP reply as soon as it accepts (as some servers do), `http` is Python's HTTP server (it
    answers requests only, so a dask client waiting for a handshake hears nothing)."""

    def __init__(self, kind: str):
        self.kind, self.connections, self.running = kind, [], True
        if kind == "http":
            self.http = http.server.ThreadingHTTPServer(("127.0.0.1", 0), http.server.SimpleHTTPRequestHandler)
            self.port = self.http.server_address[1]
            self.thread = threading.Thread(target=self.http.serve_forever, daemon=True)
        else:
            self.socket = socket.create_server(("127.0.0.1", 0))
            self.socket.settimeout(0.2)
            self.port = self.socket.getsockname()[1]
            self.thread = threading.Thread(target=self.accept, daemon=True)
        self.thread.start()

    def accept(self):
        while self.running:
            try:
                connection, _ = self.socket.accept()
            except (socket.timeout, TimeoutError):
                continue
            except OSError:
                return
            self.connections.append(connection)
            if self.kind == "banner":
                connection.sendall(b"HTTP/1.0 400 Bad Request\r\nContent-Type: text/html\r\n\r\n<html></html>")

    def close(self):
        self.running = False
        if self.kind == "http":
            self.http.shutdown()
            self.http.server_close()
        else:
            self.thread.join(5)
            self.socket.close()
        for connection in self.connections:
            connection.close()


@pytest.mark.parametrize("kind, says", [
    ("silent", "sent no dask handshake within 5 s"),
    ("http", "sent no dask handshake within 5 s"),
    ("banner", "answers, but not as a dask scheduler (it sent 'HTTP/1.0'"),
])
def test_a_server_that_is_not_a_dask_scheduler_is_reported_in_one_line_and_nothing_is_written(tmp_path, kind,
                                                                                               says):
    server = Server(kind)
    try:
        address = f"tcp://127.0.0.1:{server.port}"
        code, _, err = cli(tmp_path, "sweep", "tiny.yaml", "--out", "out", "--scheduler", address, timeout=90)
    finally:
        server.close()
    assert code is not None, "the sweep hung on a server that is not a dask scheduler"
    line = one_line(err)
    assert code == 1 and says in line and f"--scheduler {address}" in line, err
    assert not (tmp_path / "out").exists()


def test_a_refused_port_is_reported_at_once_and_nothing_is_written(tmp_path):
    with socket.create_server(("127.0.0.1", 0)) as taken:
        port = taken.getsockname()[1]  # free once closed: nothing listens there
    code, _, err = cli(tmp_path, "sweep", "tiny.yaml", "--out", "out", "--scheduler", f"tcp://127.0.0.1:{port}",
                       env={"DASK_SCHEDULER_ADDRESS": "tcp://127.0.0.1:1"})  # --scheduler wins over the variable
    assert code == 1 and f"tcp://127.0.0.1:{port}: connection refused" in one_line(err), err
    assert not (tmp_path / "out").exists()


def test_a_local_cluster_of_more_workers_than_the_cap_is_refused_in_one_line(tmp_path):
    cap = WORKERS_PER_CORE * (os.cpu_count() or 1)
    code, _, err = cli(tmp_path, "sweep", "tiny.yaml", "--out", "out", "--workers", 1000000)
    assert code == 2 and "--workers 1000000: a local cluster takes at most" in one_line(err), err
    assert f"{cap} on these" in err
    assert not (tmp_path / "out").exists()
    code, _, err = cli(tmp_path, "sweep", "tiny.yaml", "--out", "out", "--workers", cap + 1)
    assert code == 2 and not (tmp_path / "out").exists(), err


def test_dashboard_with_an_existing_scheduler_is_refused_in_one_line(tmp_path):
    code, _, err = cli(tmp_path, "sweep", "tiny.yaml", "--out", "out", "--dashboard",
                       env={"DASK_SCHEDULER_ADDRESS": "tcp://127.0.0.1:1"})
    assert code == 2 and "cannot be combined with --scheduler or DASK_SCHEDULER_ADDRESS" in one_line(err), err
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("options, named", [
    (["--scheduler", "tcp://127.0.0.1:8786"], "--scheduler"),
    (["--workers", "2"], "--workers"),
    (["--dashboard"], "--dashboard"),
])
def test_serial_with_a_cluster_option_is_refused_in_one_line(tmp_path, options, named):
    code, _, err = cli(tmp_path, "sweep", "tiny.yaml", "--out", "out", "--serial", *options)
    line = one_line(err)
    assert code == 2 and "--serial" in line and line.endswith(f"cannot be combined with {named}"), err
    assert not (tmp_path / "out").exists()


def test_run_refuses_sweep_options_for_a_file_that_is_not_a_sweep(tmp_path):
    (tmp_path / "steps.yaml").write_text("kind: steps\n")
    code, _, err = cli(tmp_path, "run", "steps.yaml", "--out", "out", "--workers", 2, "--resume")
    assert code == 2 and "--resume and --workers: only for kind: sweep files" in one_line(err), err


def test_run_takes_the_sweep_options_and_says_one_worker_in_the_singular(tmp_path):
    code, out, err = cli(tmp_path, "run", "tiny.yaml", "--out", "out", "--workers", 1)
    assert code == 0, err
    assert " on 1 worker, " in out and "1 workers" not in out, out
    code, out, err = cli(tmp_path, "run", "tiny.yaml", "--out", "out", "--workers", 1, "--resume")
    assert code == 0 and "0 run now, 2 already done" in out, (out, err)


def _listening(pids: list[int]) -> list[tuple[str, int]]:
    import psutil

    found = []
    for pid in pids:
        for connection in psutil.Process(pid).net_connections(kind="tcp"):
            if connection.status == psutil.CONN_LISTEN:
                found.append((connection.laddr.ip, connection.laddr.port))
    return found


def _http_status(host: str, port: int, path: str):
    try:
        return urllib.request.urlopen(f"http://{host}:{port}{path}", timeout=5).status
    except urllib.error.HTTPError as error:
        return error.code
    except (OSError, ValueError, http.client.HTTPException):
        return None  # not HTTP: dask's own protocol


def _sitemap(host: str, port: int):
    """The paths distributed's /sitemap.json lists (the one route its HTTP server always has), or None when the
    port does not answer HTTP."""
    try:
        with urllib.request.urlopen(f"http://{host}:{port}/sitemap.json", timeout=5) as reply:
            return json.loads(reply.read())["paths"]
    except (OSError, ValueError, KeyError, http.client.HTTPException):
        return None


def _tick_ms(dask_worker) -> float:
    """How often the worker's event loop measures its health [ms]."""
    return dask_worker.periodic_callbacks["tick"].callback_time


def test_a_local_cluster_without_dashboard_serves_no_http_route_profiles_nothing_and_listens_on_loopback_only(capsys):
    """Without --dashboard nothing only a dashboard reads runs: no HTTP route, no worker samples its running
    thread for dask's profile page (it takes the GIL from the runs every 10 ms), and the event loops measure their
    health every 200 ms, not dask's 20 ms; with --dashboard dask's defaults are kept."""
    import psutil

    from cosim.sweep.engine import _client

    me = psutil.Process()

    def listening() -> set:
        return set(_listening([me.pid] + [child.pid for child in me.children(recursive=True)]))

    before = listening()  # other tests' servers, if any
    with _client(None, 1, dashboard=False) as client:
        sockets = listening() - before
        assert len(sockets) >= 3, sockets  # the scheduler's and the worker's ports: the check is not vacuous
        dashboard = client.scheduler_info()["services"]["dashboard"]
        assert _http_status("127.0.0.1", dashboard, "/health") == 404  # an HTTP server, without routes
        sitemaps = [_sitemap(host, port) for host, port in sockets]
        assert sitemaps.count(None) < len(sitemaps), sitemaps  # the HTTP servers among the sockets are found
        assert all(paths in (None, ["/sitemap.json"]) for paths in sitemaps), sitemaps  # it lists itself alone
        for host, port in sockets:
            assert host == "127.0.0.1", (host, port)
            for path in ("/metrics", "/health", "/status", "/info/main/workers.html"):
                assert _http_status(host, port, path) in (None, 404), (host, port, path)
        profiling = client.run(lambda dask_worker: sorted(dask_worker.periodic_callbacks))
        assert len(profiling) == 1 and all("heartbeat" in names and "profile" not in names  # its callbacks are seen
                                           for names in profiling.values()), profiling
        assert set(client.run(_tick_ms).values()) == {200.0}
    with _client(None, 1, dashboard=True) as client:  # the same check finds the dashboard when it is asked for
        dashboard = client.scheduler_info()["services"]["dashboard"]
        assert _http_status("127.0.0.1", dashboard, "/health") == 200
        assert all("profile" in names for names in client.run(
            lambda dask_worker: sorted(dask_worker.periodic_callbacks)).values())
        assert set(client.run(_tick_ms).values()) == {20.0}  # dask's default
        with urllib.request.urlopen(f"http://127.0.0.1:{dashboard}/status", timeout=5) as reply:
            page = reply.read().decode()
    err = capsys.readouterr().err
    assert f"dask dashboard: http://127.0.0.1:{dashboard}/status" in err  # where it is
    without_bokeh = "Dask needs bokeh" in page  # what distributed serves when bokeh is not installed
    assert ("need bokeh >= 3.1.0, which is not installed here" in err) == without_bokeh, (err, page[:200])


def test_a_bad_stall_time_is_refused_in_one_line_before_any_work(tmp_path):
    code, _, err = cli(tmp_path, "sweep", "tiny.yaml", "--out", "out", env={"PHD_COSIM_SWEEP_STALL_SECONDS": "soon"})
    assert code == 2 and "PHD_COSIM_SWEEP_STALL_SECONDS='soon': must be a number of seconds > 0" in one_line(err), err
    assert not (tmp_path / "out").exists()
