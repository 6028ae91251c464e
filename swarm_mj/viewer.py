"""``swarm-mj view --web``: Rerun's web viewer served for one recording, on localhost only.

What it serves: the Rerun viewer compiled to WebAssembly, as a web page over HTTP on ``--web-port`` (default
9090), and the recording (an ``.rrd`` file) streamed to that page from a gRPC proxy on ``--grpc-port`` (default
9876). Both listen on 127.0.0.1 only, so nothing is exposed on other interfaces; a browser on another machine
reaches both ports through an SSH tunnel (``ssh -L WEB:localhost:WEB -L GRPC:localhost:GRPC HOST``).

The rerun command line::

    rerun --serve-web --bind 127.0.0.1 --web-viewer-port WEB --port GRPC RECORDING.rrd

with ``NO_COLOR=1`` in its environment. Once rerun prints its "Hosting a web-viewer" line we print the URL that
opens the recording, in the form::

    http://localhost:WEB/?url=rerun%2Bhttp%3A%2F%2Flocalhost%3AGRPC%2Fproxy

(the ``url`` query parameter is ``rerun+http://localhost:GRPC/proxy``, percent-encoded), taken from rerun's own
line when it gives one and built from the ports otherwise. After that only rerun's warnings and errors are passed
on, prefixed ``rerun:``, on stderr.

Why the real binary: the ``rerun`` script in the venv is a Python wrapper (``rerun_cli.__main__``) that starts the
bundled binary as a child process; stopping the wrapper would leave the servers running and the ports taken. So
the binary next to ``rerun_cli`` is run directly when that package is importable, and the ``rerun`` on ``PATH``
only as a fallback.

Why its process group is stopped: rerun is started in a new session (its own process group), so that a Ctrl-C in
the terminal reaches swarm-mj only, and swarm-mj decides when rerun stops. On Ctrl-C, SIGTERM (which the CLI turns
into KeyboardInterrupt), a start-up timeout or any other exit, SIGTERM goes to the whole group, so that rerun and
anything it started are gone and both ports are free again; if it has not exited within 10 s it is killed.
"""

from __future__ import annotations

import importlib.util
import os
import queue
import re
import shutil
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import IO
from urllib.parse import quote

STARTUP_S = 60.0  # how long rerun may take to print its "Hosting a web-viewer" line
STOP_S = 10.0  # how long rerun may take to exit after SIGTERM before it is killed
_PROBLEM = re.compile(r"\b(WARN|ERROR|Error)\b")  # rerun's warning and error lines
_ANSI = re.compile(r"\x1b\[[0-9;]*m")
_URL = re.compile(r"https?://\S+\?url=\S+")

Lines = queue.Queue[str | None]  # rerun's output lines during start-up; None once its output ends


def port_error(web_port: int, grpc_port: int) -> str | None:
    """The usage error for these ports (each 1..65535, the two different), or None when they are fine."""
    for option, port in (("--web-port", web_port), ("--grpc-port", grpc_port)):
        if not 1 <= port <= 65535:
            return f"swarm-mj view: {option} {port}: must be a port number 1..65535"
    if web_port == grpc_port:
        return f"swarm-mj view: --web-port and --grpc-port are both {web_port}; they must differ"
    return None


def find_rerun() -> str | None:
    """The real rerun binary: the one bundled with ``rerun_cli``, else ``rerun`` beside Python or on PATH."""
    spec = importlib.util.find_spec("rerun_cli")
    if spec is not None and spec.origin is not None:
        candidate = Path(spec.origin).with_name("rerun.exe" if sys.platform.startswith("win") else "rerun")
        if candidate.is_file():
            return str(candidate)
    return shutil.which("rerun", path=str(Path(sys.executable).parent)) or shutil.which("rerun")


def serve_command(binary: str, recording: Path, web_port: int, grpc_port: int) -> list[str]:
    """The rerun command line that serves ``recording`` to a browser, bound to 127.0.0.1."""
    # --bind 127.0.0.1: the URL rerun prints names localhost for the gRPC server anyway, so a browser elsewhere
    # reaches both ports through an SSH tunnel; nothing is exposed on other interfaces.
    return [
        binary, "--serve-web", "--bind", "127.0.0.1",
        "--web-viewer-port", str(web_port), "--port", str(grpc_port), str(recording),
    ]  # fmt: skip


def start(command: list[str]) -> subprocess.Popen[str]:
    """Start rerun in its own session, its stdout and stderr merged into one text pipe; raises OSError."""
    return subprocess.Popen(
        command,
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        errors="replace",
        env=dict(os.environ, NO_COLOR="1"),
        start_new_session=True,  # Ctrl-C reaches us only; we stop rerun ourselves
    )


def forward_output(stdout: IO[str], lines: Lines, started: threading.Event) -> None:
    """Drain rerun's output: queue each line until ``started`` is set, then print only warnings and errors.

    Puts None on ``lines`` when the output ends (rerun exited).
    """
    for line in stdout:
        if not started.is_set():
            lines.put(line)
        elif _PROBLEM.search(line):
            print(f"rerun: {line.rstrip()}", file=sys.stderr, flush=True)
    lines.put(None)


def stop(proc: subprocess.Popen[str]) -> None:
    """Stop rerun if it still runs: SIGTERM to its process group, then kill it after ``STOP_S``."""
    if proc.poll() is None:
        try:
            if hasattr(os, "killpg"):
                os.killpg(proc.pid, signal.SIGTERM)
            else:
                proc.terminate()
            proc.wait(timeout=STOP_S)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
        except ProcessLookupError:
            pass


def viewer_url(line: str, web_port: int, grpc_port: int) -> str | None:
    """The URL that opens the recording, when ``line`` is rerun's "Hosting a web-viewer" line; else None."""
    found = _URL.findall(line)
    if found:  # "Hosting a web-viewer at http://HOST:PORT - connect at http://...?url=rerun%2Bhttp..."
        return found[-1]
    if "Hosting a web-viewer" in line:
        grpc = quote(f"rerun+http://localhost:{grpc_port}/proxy", safe="")
        return f"http://localhost:{web_port}/?url={grpc}"
    return None


def _exited_early(proc: subprocess.Popen[str], seen: list[str], web_port: int, grpc_port: int) -> None:
    """Report rerun exiting before the viewer came up (e.g. a port in use), with its errors or last lines."""
    proc.wait()
    errors = [s for s in seen if _PROBLEM.search(s)] or seen[-20:]
    in_use = "in use" in "".join(seen)
    hint = " (a port is in use: pick others with --web-port/--grpc-port)" if in_use else ""
    print(
        f"swarm-mj view: rerun exited (status {proc.returncode}) before the web viewer came up on "
        f"--web-port {web_port} / --grpc-port {grpc_port}{hint}:",
        file=sys.stderr,
    )
    print("".join(errors), end="", file=sys.stderr)


def wait_for_url(proc: subprocess.Popen[str], lines: Lines, web_port: int, grpc_port: int) -> str | None:
    """Read rerun's start-up output until its "Hosting a web-viewer" line and return the URL.

    On a timeout (after stopping rerun) or an early exit, print why on stderr and return None.
    """
    deadline = time.monotonic() + STARTUP_S
    seen: list[str] = []
    while True:
        try:
            line = lines.get(timeout=max(0.0, deadline - time.monotonic()))
        except queue.Empty:
            stop(proc)
            print(f"swarm-mj view: the Rerun web viewer did not come up within {STARTUP_S:.0f} s", file=sys.stderr)
            print("".join(seen[-20:]), end="", file=sys.stderr)
            return None
        if line is None:  # rerun exited before serving, e.g. a port in use
            _exited_early(proc, seen, web_port, grpc_port)
            return None
        line = _ANSI.sub("", line)
        seen.append(line)
        url = viewer_url(line, web_port, grpc_port)
        if url is not None:
            return url


def serve_web(recording: Path, web_port: int, grpc_port: int) -> int:
    """Serve ``recording`` in Rerun's web viewer until Ctrl-C or SIGTERM; the exit status for the CLI.

    0 after Ctrl-C/SIGTERM; 1 when rerun is missing, fails to start or come up, or stops on its own.
    """
    binary = find_rerun()
    if binary is None:
        print("swarm-mj view: the rerun executable was not found (pip install rerun-sdk)", file=sys.stderr)
        return 1
    try:
        proc = start(serve_command(binary, recording, web_port, grpc_port))
    except OSError as exc:
        print(f"swarm-mj view: cannot start {binary}: {exc}", file=sys.stderr)
        return 1
    lines: Lines = queue.Queue()
    started = threading.Event()
    assert proc.stdout is not None
    threading.Thread(target=forward_output, args=(proc.stdout, lines, started), daemon=True).start()
    try:
        url = wait_for_url(proc, lines, web_port, grpc_port)
        if url is None:
            return 1
        started.set()
        print(f"Rerun web viewer: {url}", flush=True)
        print(
            f"serving {recording} until Ctrl-C; from another machine first run "
            f"ssh -L {web_port}:localhost:{web_port} -L {grpc_port}:localhost:{grpc_port} HOST",
            flush=True,
        )
        code = proc.wait()
        print(f"swarm-mj view: rerun stopped (status {code})", file=sys.stderr)
        return 1 if code else 0
    except KeyboardInterrupt:
        stop(proc)
        return 0
    finally:
        stop(proc)
