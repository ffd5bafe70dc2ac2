"""Headless-Chromium screenshots of the pages :func:`jumpbot_pin.output.viewer.record_html` writes.

Test support only (the package itself never starts a browser): :func:`find_chromium` finds a browser on
PATH and :func:`screenshot_html` renders a page, paused at a chosen animation time, to a PNG.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import signal
import subprocess
import tempfile
from pathlib import Path

from jumpbot_pin.checks import as_positive
from jumpbot_pin.errors import InvalidArgumentError, ViewerError

__all__ = ["find_chromium", "screenshot_html"]

_CHROMIUM_NAMES = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")

_SEEK_SCRIPT = """<script>
(function () {{
  document.querySelectorAll(".dg").forEach(function (e) {{ e.style.display = "none"; }});
  var a = viewer.animator;
  a.pause();
  if (a.actions.length > 0) {{ a.seek({time}); }}
  viewer.set_dirty();
}})();
</script>
"""

_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--disable-gpu",
    "--no-first-run",
    "--no-default-browser-check",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--disable-extensions",
    "--disable-crash-reporter",
    "--disable-breakpad",
    "--hide-scrollbars",
)


def find_chromium() -> str | None:
    """Path of a Chromium (or Chrome) executable on PATH, or None."""
    for name in _CHROMIUM_NAMES:
        found = shutil.which(name)
        if found:
            return found
    return None


def screenshot_html(
    html_path: str | Path,
    png_path: str | Path,
    *,
    time: float = 0.0,  # noqa: A002 - animation time, s
    width: int = 1280,
    height: int = 720,
    timeout: float = 90.0,
    chromium: str | None = None,
) -> Path:
    """Render a page written by ``record_html``, paused at animation time ``time`` (s), to a PNG.

    Uses headless Chromium (software WebGL through SwiftShader) on a temporary copy of the page with a
    small script appended that pauses the animation at ``time`` and hides MeshCat's control panel.
    The browser runs in its own process group, killed whole if it takes longer than ``timeout`` s.

    Raises:
        ViewerError: no Chromium found, the browser failed or timed out, or it wrote no image.
    """
    html_path = Path(html_path)
    png_path = Path(png_path)
    time_s = as_positive(time, "time", allow_zero=True)
    timeout = as_positive(timeout, "timeout")
    if int(width) <= 0 or int(height) <= 0:
        raise InvalidArgumentError("width/height", "expected positive pixel sizes", (width, height))
    browser = chromium or find_chromium()
    if browser is None:
        raise ViewerError("no Chromium found on PATH (Debian: apt-get install -y chromium)")
    page = _seeking_page(html_path, time_s)
    png_path.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="jumpbot-shot-") as tmp:
        tmp = Path(tmp)
        page_copy = tmp / "page.html"
        page_copy.write_text(page, encoding="utf-8")
        shot = tmp / "shot.png"
        args = [
            browser,
            *_FLAGS,
            f"--user-data-dir={tmp / 'profile'}",
            f"--window-size={int(width)},{int(height)}",
            "--virtual-time-budget=3000",
            f"--screenshot={shot}",
            page_copy.as_uri(),
        ]
        _run_browser(args, timeout)
        if not shot.is_file() or shot.stat().st_size == 0:
            raise ViewerError(f"Chromium wrote no screenshot of {html_path}")
        shutil.copyfile(shot, png_path)
    return png_path


def _seeking_page(html_path: Path, time_s: float) -> str:
    """The page at ``html_path`` with the script that pauses it at ``time_s`` appended to its body."""
    try:
        page = html_path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ViewerError(f"cannot read {html_path} ({exc})") from exc
    if "</body>" not in page or "MeshCat.Viewer" not in page:
        raise ViewerError(f"{html_path} is not a MeshCat page")
    return page.replace("</body>", _SEEK_SCRIPT.format(time=repr(float(time_s))) + "</body>", 1)


def _run_browser(args: list[str], timeout: float) -> None:
    try:
        proc = subprocess.Popen(
            args,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            start_new_session=True,
        )
    except OSError as exc:
        raise ViewerError(f"cannot start the browser {args[0]} ({exc})") from exc
    try:
        _, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        _kill_group(proc)
        raise ViewerError(f"Chromium did not finish within {timeout:g} s") from None
    finally:
        _kill_group(proc)
    if proc.returncode != 0:
        tail = err.decode("utf-8", "replace").strip().splitlines()[-3:]
        raise ViewerError(f"Chromium exited with code {proc.returncode}: {' | '.join(tail)}")


def _kill_group(proc: subprocess.Popen) -> None:
    """Kill the process group the browser was started in (its helpers too), then reap it."""
    with contextlib.suppress(ProcessLookupError, PermissionError):
        os.killpg(proc.pid, signal.SIGKILL)
    with contextlib.suppress(subprocess.TimeoutExpired):
        proc.wait(timeout=5)
    if proc.stderr is not None:
        proc.stderr.close()
