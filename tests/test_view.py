"""``swarm-mj view --web``: Rerun's web viewer served for a recording, on localhost only."""

from __future__ import annotations

import base64
import contextlib
import fcntl
import io
import json
import os
import queue
import re
import select
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time
import urllib.request
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from conftest import cli, default_sigint, free_port

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / "runs" / "examples" / "footbots.toml"
STARTUP_S = 120  # generous, only so that a broken viewer fails instead of hanging

pytestmark = pytest.mark.skipif(sys.platform == "win32", reason="uses POSIX signals")


def two_free_ports() -> tuple[int, int]:
    while True:
        a, b = free_port(), free_port()
        if a != b:
            return a, b


@pytest.fixture(scope="module")
def recording(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("view") / "out"
    assert cli("run", EXAMPLE, "--out", out, "--record", "--duration", "5", "--quiet") == 0
    path = out / "recording.rrd"
    assert path.is_file()
    return path


class Viewer:
    def __init__(self, proc: subprocess.Popen, url: str, web_port: int, grpc_port: int, stderr: Path):
        self.proc, self.url, self.web_port, self.grpc_port, self.stderr = proc, url, web_port, grpc_port, stderr


@contextlib.contextmanager
def serving(recording: Path, tmp_path: Path) -> Iterator[Viewer]:
    """Run ``python -m swarm_mj.cli view --web`` on free ports until its URL line; stop it on exit."""
    web_port, grpc_port = two_free_ports()
    stderr = tmp_path / "view.stderr"
    command = [sys.executable, "-m", "swarm_mj.cli", "view", "--web", "--web-port", web_port, "--grpc-port", grpc_port]
    with stderr.open("w") as err:
        proc = subprocess.Popen(
            [str(c) for c in [*command, recording]],
            stdout=subprocess.PIPE,
            stderr=err,
            text=True,
            cwd=ROOT,
            preexec_fn=default_sigint,
        )
    lines: queue.Queue[str | None] = queue.Queue()

    def pump() -> None:
        for line in proc.stdout:
            lines.put(line)
        lines.put(None)

    threading.Thread(target=pump, daemon=True).start()
    try:
        url = None
        while url is None:
            try:
                line = lines.get(timeout=STARTUP_S)
            except queue.Empty:
                pytest.fail(f"no URL line from swarm-mj view --web; stderr:\n{stderr.read_text()}")
            if line is None:
                proc.wait()
                pytest.fail(f"swarm-mj view --web exited {proc.returncode}; stderr:\n{stderr.read_text()}")
            if line.startswith("Rerun web viewer: "):
                url = line.removeprefix("Rerun web viewer: ").strip()
        yield Viewer(proc, url, web_port, grpc_port, stderr)
    finally:
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
            try:
                proc.wait(timeout=60)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()


def refused(port: int) -> bool:
    with socket.socket() as s:
        return s.connect_ex(("127.0.0.1", port)) != 0


def test_web_serves_the_viewer_and_stops_on_ctrl_c(recording, tmp_path):
    with serving(recording, tmp_path) as viewer:
        # the URL loads this recording: the web page on --web-port, the data from the gRPC proxy on --grpc-port
        assert re.fullmatch(
            rf"http://(127\.0\.0\.1|localhost):{viewer.web_port}/?\?url=rerun%2Bhttp%3A%2F%2F"
            rf"(127\.0\.0\.1|localhost)%3A{viewer.grpc_port}%2Fproxy",
            viewer.url,
        ), viewer.url
        with urllib.request.urlopen(f"http://127.0.0.1:{viewer.web_port}/", timeout=STARTUP_S) as page:
            assert page.status == 200
            assert b"<html" in page.read().lower()
        with urllib.request.urlopen(viewer.url, timeout=STARTUP_S) as page:
            assert page.status == 200
        assert not refused(viewer.grpc_port)
        viewer.proc.send_signal(signal.SIGINT)  # Ctrl-C
        assert viewer.proc.wait(timeout=60) == 0, viewer.stderr.read_text()
        # rerun itself is gone, not only our process: nothing listens on either port any more
        assert refused(viewer.web_port) and refused(viewer.grpc_port)


def test_web_stops_on_sigterm(recording, tmp_path):
    with serving(recording, tmp_path) as viewer:
        viewer.proc.send_signal(signal.SIGTERM)
        assert viewer.proc.wait(timeout=60) == 0, viewer.stderr.read_text()
        assert refused(viewer.web_port) and refused(viewer.grpc_port)


def _view_on_a_busy_web_port(recording) -> tuple[int, subprocess.CompletedProcess]:
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        web_port = busy.getsockname()[1]
        grpc_port = free_port()
        proc = subprocess.run(
            [sys.executable, "-m", "swarm_mj.cli", "view", "--web", "--web-port", str(web_port)]
            + ["--grpc-port", str(grpc_port), str(recording)],
            capture_output=True,
            text=True,
            cwd=ROOT,
            timeout=STARTUP_S,
        )
    return web_port, proc


def test_web_port_in_use_exits_1_with_the_reason(recording):
    # up to three tries on fresh ports: in a loaded full suite the gRPC port picked free can be
    # taken by another test's server before rerun binds it, which is another (correct) exit 1
    for _ in range(3):
        web_port, proc = _view_on_a_busy_web_port(recording)
        if str(web_port) in proc.stderr:
            break
    assert proc.returncode == 1, proc.stderr
    assert "in use" in proc.stderr and str(web_port) in proc.stderr, proc.stderr
    assert "Rerun web viewer:" not in proc.stdout


@pytest.mark.parametrize("option", ["--web-port", "--grpc-port"])
@pytest.mark.parametrize("value", ["0", "65536", "-1"])
def test_bad_port_exits_2_naming_it(recording, capsys, option, value):
    assert cli("view", "--web", f"{option}={value}", recording) == 2
    err = capsys.readouterr().err
    assert option in err and value in err


def test_same_ports_exit_2(recording, capsys):
    assert cli("view", "--web", "--web-port", "9100", "--grpc-port", "9100", recording) == 2
    assert "--web-port" in capsys.readouterr().err


def test_web_missing_recording_exits_2(tmp_path, capsys):
    missing = tmp_path / "nope.rrd"
    assert cli("view", "--web", missing) == 2
    assert str(missing) in capsys.readouterr().err


# --- a headless browser shows the recording -------------------------------------------------------------------


def _chromium() -> str | None:
    return next(filter(None, map(shutil.which, ["chromium", "chromium-browser", "google-chrome"])), None)


# run argv[3:] with fd argv[1] as its fd 3 and fd argv[2] as its fd 4
_EXEC_ON_3_4 = (
    "import os, sys; a, b = int(sys.argv[1]), int(sys.argv[2]); os.dup2(a, 3); os.dup2(b, 4); os.close(a); "
    "os.close(b); os.execvp(sys.argv[3], sys.argv[3:])"
)


def _above(fd: int, lowest: int) -> int:
    moved = fcntl.fcntl(fd, fcntl.F_DUPFD, lowest)
    os.close(fd)
    return moved


class DevTools:
    """The Chrome DevTools protocol over --remote-debugging-pipe (fd 3 in, fd 4 out, NUL-separated JSON)."""

    def __init__(self, browser: str, profile: Path):
        to_browser_r, self._to_browser = os.pipe()
        self._from_browser, from_browser_w = os.pipe()
        # the browser's ends move to fds >= 10 first, so that putting them on 3 and 4 cannot clobber one of them
        to_browser_r, from_browser_w = (_above(fd, 10) for fd in (to_browser_r, from_browser_w))
        flags = [
            "--headless",
            "--no-sandbox",
            "--use-angle=swiftshader",  # software WebGL: no GPU needed
            "--enable-unsafe-swiftshader",
            "--window-size=1280,800",
            "--no-first-run",
            f"--user-data-dir={profile}",
            "--remote-debugging-pipe",
            "about:blank",
        ]
        self.proc = subprocess.Popen(
            [sys.executable, "-c", _EXEC_ON_3_4, str(to_browser_r), str(from_browser_w), browser, *flags],
            pass_fds=(to_browser_r, from_browser_w),
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        os.close(to_browser_r)
        os.close(from_browser_w)
        self._buffer = b""
        self._id = 0

    def call(self, method: str, params: dict | None = None, session: str | None = None) -> dict:
        self._id += 1
        message = {"id": self._id, "method": method, "params": params or {}}
        if session:
            message["sessionId"] = session
        os.write(self._to_browser, json.dumps(message).encode() + b"\0")
        while True:
            while b"\0" not in self._buffer:
                ready, _, _ = select.select([self._from_browser], [], [], STARTUP_S)
                chunk = os.read(self._from_browser, 1 << 20) if ready else b""
                if not chunk:
                    raise RuntimeError(f"no answer from the browser to {method}")
                self._buffer += chunk
            raw, self._buffer = self._buffer.split(b"\0", 1)
            reply = json.loads(raw)
            if reply.get("id") == self._id:
                if "error" in reply:
                    raise RuntimeError(f"{method}: {reply['error']}")
                return reply["result"]

    def close(self) -> None:
        with contextlib.suppress(OSError):
            os.close(self._to_browser)
        os.close(self._from_browser)
        self.proc.terminate()
        try:
            self.proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()


def _looks_rendered(png: bytes) -> tuple[bool, str]:
    """The loaded viewer showing the arena: many colours (3D shading, plot, labels) and a coloured 3D scene.

    Rerun's "Loading Application Bundle" page has a few hundred colours and nothing saturated; its welcome page
    (viewer up, no recording) about a thousand, nearly all grey; the footbots recording several thousand, with the
    brown walls, blue robots and yellow lights making a few percent of the pixels strongly coloured.
    """
    from PIL import Image

    rgb = np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)
    colours = len(np.unique(rgb.reshape(-1, 3), axis=0))
    saturated = float(((rgb.max(axis=-1) - rgb.min(axis=-1)) > 40).mean())
    std = float(rgb.std())
    stats = f"{colours} colours, {saturated:.1%} saturated pixels, std {std:.1f}"
    return colours >= 2000 and saturated >= 0.02 and std >= 20, stats


@pytest.mark.skipif(_chromium() is None, reason="Chromium is not installed (headless screenshot of the web viewer)")
def test_headless_browser_renders_the_recording(recording, tmp_path):
    pytest.importorskip("PIL", reason="Pillow reads the screenshot")
    shot = tmp_path / "viewer.png"
    with serving(recording, tmp_path) as viewer:
        browser = DevTools(_chromium(), tmp_path / "profile")
        try:
            page = next(t for t in browser.call("Target.getTargets")["targetInfos"] if t["type"] == "page")
            session = browser.call("Target.attachToTarget", {"targetId": page["targetId"], "flatten": True})
            session = session["sessionId"]
            browser.call("Page.navigate", {"url": viewer.url}, session)
            # The page downloads and compiles the viewer (WebAssembly), then streams the recording from the gRPC
            # port: screenshot until it shows the scene, giving up only after a generous while.
            deadline = time.monotonic() + 4 * STARTUP_S
            while True:
                time.sleep(2)
                png = base64.b64decode(browser.call("Page.captureScreenshot", {"format": "png"}, session)["data"])
                shot.write_bytes(png)
                ok, stats = _looks_rendered(png)
                if ok or time.monotonic() > deadline:
                    break
        finally:
            browser.close()
    assert ok, f"the web viewer did not show the recording ({stats}); see {shot}"
