"""The replay page of problem 3 in headless Chromium, offline: it renders and it plays.

Chromium is Debian's ``chromium`` package; the test set-up installs it where it is missing and
the suite runs as root with apt-get (as in CI), and skips with the reason otherwise. The
network is cut three ways (no name resolution, a dead proxy, and a network namespace without
interfaces where ``unshare`` works), and Chromium's net log must show no request from the page.
The screenshot of the last run is kept as ``docs/replay_p3.png`` (shown in the README).
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import warnings
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from hsplan.viewer.three import read_commands

from .conftest import ROOT

DOCS_SHOT = ROOT / "docs" / "replay_p3.png"
WINDOW = (1024, 768)


def _find_chromium() -> str | None:
    for candidate in ("/usr/lib/chromium/chromium", "chromium", "chromium-browser"):
        found = shutil.which(candidate)
        if found:
            return found
    return None


@pytest.fixture(scope="module")
def chromium() -> str:
    found = _find_chromium()
    if found is None and shutil.which("apt-get") and os.geteuid() == 0:
        env = {**os.environ, "DEBIAN_FRONTEND": "noninteractive"}
        install = ["apt-get", "install", "-y", "-q", "--no-install-recommends", "chromium"]
        done = subprocess.run(install, env=env, capture_output=True, text=True, timeout=900)
        if done.returncode != 0:  # stale package lists: refresh them once
            subprocess.run(["apt-get", "update", "-q"], env=env, capture_output=True, timeout=600)
            done = subprocess.run(install, env=env, capture_output=True, text=True, timeout=900)
        found = _find_chromium()
        if found is None:
            pytest.skip(
                "headless Chromium is missing and `apt-get install chromium` failed: "
                + (done.stderr.strip().splitlines() or ["no output"])[-1]
            )
    if found is None:
        pytest.skip(
            "headless Chromium is missing (install Debian's chromium package; the test "
            "installs it itself only as root with apt-get)"
        )
    return found


def _offline_prefix() -> list[str]:
    """``unshare -n`` (a network namespace with no interface up) where it works here."""
    unshare = shutil.which("unshare")
    if unshare and subprocess.run([unshare, "-n", "true"], capture_output=True).returncode == 0:
        return [unshare, "-n"]
    return []


def _screenshot(
    chromium: str, url: str, out: Path, work: Path, *, budget_ms: int, net_log: Path | None = None
) -> np.ndarray:
    home = work / "home"
    env = {
        **os.environ,
        "HOME": str(home),
        "XDG_CONFIG_HOME": str(home / ".config"),
        "XDG_CACHE_HOME": str(home / ".cache"),
        "GSETTINGS_BACKEND": "memory",
    }
    command = [
        *_offline_prefix(),
        chromium,
        "--headless",
        "--no-sandbox",  # as root
        "--use-angle=swiftshader",
        "--enable-unsafe-swiftshader",  # software WebGL
        f"--window-size={WINDOW[0]},{WINDOW[1]}",
        "--hide-scrollbars",
        f"--user-data-dir={work / 'profile'}",
        "--no-first-run",
        "--no-default-browser-check",
        "--disable-background-networking",
        "--disable-component-update",
        "--host-resolver-rules=MAP * ~NOTFOUND",
        "--proxy-server=127.0.0.1:9",
        "--log-level=3",
        f"--virtual-time-budget={budget_ms}",
        f"--screenshot={out}",
    ]
    if net_log is not None:
        command.append(f"--log-net-log={net_log}")
    done = subprocess.run(
        [*command, url],
        env=env,
        capture_output=True,
        text=True,
        timeout=180,
        start_new_session=True,
    )
    assert out.is_file(), f"no screenshot (exit {done.returncode}): {done.stderr[-2000:]}"
    return np.asarray(Image.open(out).convert("RGB"))


def _page_requests(net_log: Path) -> tuple[list[str], int]:
    """URLs the page requested (Chromium's own background requests have no origin), and the
    number of TCP connections and DNS look-ups attempted."""
    text = net_log.read_text().rstrip()
    if not text.endswith("}"):  # a log the browser did not close
        text = text.rstrip(",") + "]}"
    log = json.loads(text)
    names = {v: k for k, v in log["constants"]["logEventTypes"].items()}
    requests, sockets = [], 0
    for event in log.get("events", []):
        name = names.get(event["type"], "")
        params = event.get("params", {})
        # A request's first event has the url; Chromium's own have the initiator "not an
        # origin", the page's its origin ("null" for a file).
        first = name == "URL_REQUEST_START_JOB" and "url" in params
        if first and params.get("initiator") != "not an origin":
            requests.append(str(params["url"]))
        if name in ("TCP_CONNECT", "HOST_RESOLVER_DNS_TASK"):
            sockets += 1
    return requests, sockets


def _colours(image: np.ndarray) -> int:
    return len(np.unique(image.reshape(-1, 3), axis=0))


def test_the_p3_replay_renders_and_plays_offline(
    chromium: str, p3_replay: tuple[Path, Path], tmp_path: Path
) -> None:
    _, page = p3_replay
    url = page.resolve().as_uri()
    net_log = tmp_path / "net.json"
    early = _screenshot(chromium, url, tmp_path / "early.png", tmp_path, budget_ms=1000)
    late = _screenshot(
        chromium, url, tmp_path / "late.png", tmp_path, budget_ms=4000, net_log=net_log
    )
    assert early.shape[:2] == (WINDOW[1], WINDOW[0])
    # Not blank: a shaded scene, not a background and a caption.
    assert _colours(late) > 1000
    # The animation advances: the robot moved between the two shots; where it was and is
    # (the pixels that changed) is drawn with many colours (shaded meshes), not one.
    moved = np.any(np.abs(early.astype(int) - late.astype(int)) > 24, axis=2)
    assert moved.sum() > 2000
    rows, cols = np.nonzero(moved)
    region = (slice(rows.min(), rows.max() + 1), slice(cols.min(), cols.max() + 1))
    assert _colours(early[region]) > 200 and _colours(late[region]) > 200
    # Offline: the page requested nothing, and nothing reached the network.
    requests, sockets = _page_requests(net_log)
    assert requests == [] and sockets == 0, (requests, sockets)

    # page.html#t=T opens paused at T: the start and the end differ, and a second shot of
    # the end is the same picture (the clock no longer moves it). The end is the README's.
    clip = next(c for c in read_commands(page.read_text()) if c["type"] == "set_animation")
    times = clip["animations"][0]["clip"]["tracks"][0]["times"]
    end = float(times[-1]) / clip["animations"][0]["clip"]["fps"]
    shot = tmp_path / "end.png"
    final = _screenshot(chromium, f"{url}#t={end:.3f}", shot, tmp_path, budget_ms=1500)
    again = _screenshot(
        chromium, f"{url}#t={end:.3f}", tmp_path / "b.png", tmp_path, budget_ms=3000
    )
    start = _screenshot(chromium, f"{url}#t=0", tmp_path / "s.png", tmp_path, budget_ms=3000)
    assert _colours(final) > 1000
    assert np.array_equal(final, again)
    assert np.any(np.abs(final.astype(int) - start.astype(int)) > 24, axis=2).sum() > 2000
    _keep(shot, DOCS_SHOT)


def _keep(shot: Path, kept: Path) -> None:
    """Keep the last run's picture in docs/ (unchanged bytes are not rewritten; a read-only
    checkout only warns)."""
    if kept.is_file() and kept.read_bytes() == shot.read_bytes():
        return
    try:
        kept.parent.mkdir(exist_ok=True)
        shutil.copyfile(shot, kept)
    except OSError as exc:
        warnings.warn(f"cannot keep the screenshot as {kept}: {exc}", stacklevel=2)


def test_the_net_log_shows_a_page_that_fetches(chromium: str, tmp_path: Path) -> None:
    """The offline check can fail: a page that loads an image from the web is caught."""
    page = tmp_path / "fetching.html"
    page.write_text('<html><body><img src="https://example.com/x.png"></body></html>')
    net_log = tmp_path / "net.json"
    url = page.as_uri()
    _screenshot(chromium, url, tmp_path / "x.png", tmp_path, budget_ms=500, net_log=net_log)
    requests, _ = _page_requests(net_log)
    assert requests == ["https://example.com/x.png"]
