"""`hsplan replay`: a result in 3D, as one self-contained HTML page."""

from __future__ import annotations

import os
import sys
import webbrowser
from pathlib import Path
from typing import Annotated

import typer

from hsplan.cli.base import app
from hsplan.cli.output import console, error_console, interruptible, user_errors
from hsplan.io import check_output

#: Frame rates the replay accepts (declared here for typer; the library takes any positive).
MAX_FPS = 240


@app.command()
def replay(
    result: Annotated[
        Path,
        typer.Argument(help="Result JSON written by `hsplan plan`.", show_default=False),
    ],
    html: Annotated[
        Path | None,
        typer.Option("--html", help="Page to write (default: the result's file name with .html)."),
    ] = None,
    scene: Annotated[
        Path | None,
        typer.Option(
            help="Scene YAML to rebuild (default: the file the result names); it must be the "
            "scene as planned."
        ),
    ] = None,
    fps: Annotated[int, typer.Option(min=1, max=MAX_FPS, help="Animation frames per second.")] = 30,
    open_page: Annotated[
        bool, typer.Option("--open", help="Open the page in the default browser.")
    ] = False,
) -> None:
    """Write a 3D replay of a result: robot meshes, obstacles, floor, target frame, and the
    path as an animation (play / pause / scrub under Open Controls, Animations) with the base
    and end-effector traces; a result with a trajectory plays it in real time. One HTML file, viewer inlined: it opens offline, no server runs.

    The scene is rebuilt from the file the result names (or --scene) and checked against the
    result's sha256 digests: a scene or robot changed since planning is refused (exit 2), as
    is a result without a path.
    """
    out = html if html is not None else result.with_suffix(".html")
    with interruptible("nothing written"), user_errors():
        from hsplan.viewer.replay import replay as write_replay
        from hsplan.viewer.three import require_viewer

        require_viewer()
        check_output(out, "--html")
        page = write_replay(result, out, scene=scene, fps=fps)
    console().print(
        f"replay: {out} ({page.bytes / 1e6:.2f} MB; {page.frames} frames, "
        f"{page.duration:.1f} s at {fps} fps)",
        markup=False,
    )
    if open_page:
        show(out)


def show(page: Path) -> None:
    """Open ``page`` in the user's browser, or say how to where there is no display (a
    console browser would block the terminal and cannot show WebGL)."""
    graphical = sys.platform == "darwin" or any(
        os.environ.get(v) for v in ("DISPLAY", "WAYLAND_DISPLAY")
    )
    if not (graphical and webbrowser.open(page.resolve().as_uri())):
        error_console().print(
            f"warning: no graphical browser here; open {page.resolve().as_uri()} in one",
            markup=False,
        )
