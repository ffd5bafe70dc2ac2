"""Where drawing commands go: a MeshCat server (started here or already running) and the scene mirror.

Owns the meshcat-server subprocess (started in its own session, stopped on close), the ZeroMQ request
socket to it (every exchange has a timeout, :class:`~jumpbot_pin.errors.ViewerError` when it expires),
and :class:`Window`, meshcat's window interface, which sends each command to the server (if any) and
records it in a :class:`~jumpbot_pin.output.scene_mirror.SceneMirror` for the offline page.

meshcat's ``captureImage`` waits forever when no browser is connected; nothing here calls it.
"""

from __future__ import annotations

import contextlib
import os
import selectors
import subprocess
import sys
import time

import umsgpack
import zmq

from ..errors import ViewerError
from .scene_mirror import SceneMirror

__all__ = ["Window", "open_window"]


class Window:
    """meshcat's window interface (``send``, ``get_scene``, ...) over an optional server plus a mirror."""

    def __init__(self, socket: zmq.Socket | None, web_url: str | None, zmq_url: str | None, server_proc=None):
        self.zmq_socket = socket
        self.web_url = web_url
        self.zmq_url = zmq_url
        self.server_proc = server_proc
        self.mirror = SceneMirror()

    def send(self, command) -> None:
        """Send one meshcat command to the server (waiting for its answer) and record it in the mirror."""
        data = command.lower()
        packed = umsgpack.packb(data)
        if self.zmq_socket is not None:
            frames = [data["type"].encode("utf-8"), data["path"].encode("utf-8"), packed]
            _exchange(self.zmq_socket, frames, self.zmq_url)
        self.mirror.record(data["type"], data["path"], packed)

    def get_scene(self) -> str:
        """The mirrored scene as a self-contained HTML page."""
        return self.mirror.html()

    def get_image(self):
        """Not supported: raises :class:`~jumpbot_pin.errors.ViewerError`."""
        raise ViewerError(
            "capturing an image from a live viewer is not supported (it blocks without a browser)"
        )

    def open(self):
        """Open the server's page in the system's web browser."""
        if self.web_url is None:
            raise ViewerError("this viewer has no server (offline); there is no page to open")
        import webbrowser

        webbrowser.open(self.web_url, new=2)
        return self

    def close(self) -> None:
        """Drop the connection and stop the server this window started (if any). Safe to call twice."""
        if self.zmq_socket is not None:
            self.zmq_socket.close(linger=0)
            self.zmq_socket = None
        if self.server_proc is not None:
            _stop(self.server_proc)
            self.server_proc = None


def open_window(zmq_url: str | None, *, offline: bool, timeout: float) -> Window:
    """A window on the server at ``zmq_url``, on a server started here (None), or on none (offline).

    Raises:
        ViewerError: the server did not start, or did not answer within ``timeout`` s.
    """
    if offline:
        return Window(None, None, None)
    proc = None
    if zmq_url is None:
        proc, zmq_url, web_url = _start_server(timeout)
    socket = _open_socket(zmq_url, timeout)
    try:
        web_url = _exchange(socket, [b"url"], zmq_url).decode("utf-8")
    except ViewerError:
        socket.close(linger=0)
        if proc is not None:
            _stop(proc)
        raise ViewerError(f"no MeshCat server answered at {zmq_url} within {timeout:g} s") from None
    return Window(socket, web_url, zmq_url, proc)


def _exchange(socket: zmq.Socket, frames: list[bytes], url: str | None) -> bytes:
    try:
        socket.send_multipart(frames)
        return socket.recv()
    except zmq.Again:
        raise ViewerError(f"the MeshCat server at {url} did not answer in time") from None
    except zmq.ZMQError as exc:
        raise ViewerError(f"talking to the MeshCat server at {url} failed ({exc})") from None


def _open_socket(zmq_url: str, timeout: float) -> zmq.Socket:
    socket = zmq.Context.instance().socket(zmq.REQ)
    socket.setsockopt(zmq.LINGER, 0)
    socket.setsockopt(zmq.RCVTIMEO, int(timeout * 1000))
    socket.setsockopt(zmq.SNDTIMEO, int(timeout * 1000))
    socket.connect(zmq_url)
    return socket


def _start_server(timeout: float) -> tuple[subprocess.Popen, str, str]:
    """Start ``meshcat.servers.zmqserver`` in its own session; return (process, zmq URL, web URL)."""
    proc = subprocess.Popen(
        [sys.executable, "-u", "-m", "meshcat.servers.zmqserver"],
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        stdin=subprocess.DEVNULL,
        start_new_session=True,
    )
    urls: dict[str, str] = {}
    deadline = time.monotonic() + timeout
    with selectors.DefaultSelector() as selector:
        selector.register(proc.stdout, selectors.EVENT_READ)
        buffer = b""
        while "web_url" not in urls:
            left = deadline - time.monotonic()
            if left <= 0 or proc.poll() is not None:
                _stop(proc)
                why = "timed out" if left <= 0 else f"exited with code {proc.returncode}"
                raise ViewerError(f"the MeshCat server did not start ({why})")
            if not selector.select(timeout=min(left, 0.2)):
                continue
            chunk = os.read(proc.stdout.fileno(), 4096)
            if not chunk:
                continue
            buffer += chunk
            *done, buffer = buffer.split(b"\n")
            for line in done:
                key, _, value = line.decode("utf-8", "replace").strip().partition("=")
                if key in ("zmq_url", "web_url"):
                    urls[key] = value
    # Nobody reads the server's output from here on; send it nowhere so a full pipe cannot stall it.
    proc.stdout.close()
    return proc, urls["zmq_url"], urls["web_url"]


def _stop(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        proc.kill()
    with contextlib.suppress(subprocess.TimeoutExpired):
        proc.wait(timeout=5)
    for stream in (proc.stdout, proc.stderr, proc.stdin):
        if stream is not None:
            stream.close()
