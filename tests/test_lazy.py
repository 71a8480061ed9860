"""Deferred imports (hsplan.lazy): TOPP-RA loads without matplotlib, which still works."""

from __future__ import annotations

import subprocess
import sys
import types

from hsplan.lazy import deferred


def test_timing_a_path_does_not_import_matplotlib_until_it_is_used() -> None:
    code = (
        "import sys, hsplan.trajectory.timing, toppra.parametrizer as p\n"
        "print('matplotlib' in sys.modules)\n"
        "import matplotlib\n"
        "matplotlib.use('Agg')\n"
        "import matplotlib.pyplot as plt\n"
        "print(p.plt.figure is plt.figure, type(plt).__name__)\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stdout.split() == ["False", "True", "module"], done.stdout


def test_a_stand_in_leaves_sys_modules_and_loads_the_real_module() -> None:
    name = "json.decoder"
    saved = {key: sys.modules.pop(key) for key in ("json", "json.decoder", "json.scanner")}
    try:
        with deferred("json", name):
            import json.decoder as stand_in

            assert isinstance(stand_in, types.ModuleType) and "json" in sys.modules
            assert type(sys.modules[name]).__name__ == "_Deferred"
        assert "json" not in sys.modules and name not in sys.modules
        assert stand_in.JSONDecodeError.__module__ == "json.decoder"  # the real one, loaded
        import json

        assert type(json).__name__ == "module"
    finally:
        sys.modules.update(saved)


def test_a_module_already_imported_is_left_alone() -> None:
    import numpy

    with deferred("numpy"):
        import numpy as again
    assert again is numpy


def test_toppra_loads_without_scipy_interpolate_whose_names_still_work() -> None:
    """A path is timed without importing scipy.interpolate; TOPP-RA's own spline
    interpolator, which calls a lent name, imports it then and works."""
    code = (
        "import sys, numpy as np, hsplan.trajectory.timing\n"
        "import toppra\n"
        "print('scipy.interpolate' in sys.modules)\n"
        "path = toppra.SplineInterpolator([0.0, 1.0, 2.0], [[0.0], [1.0], [0.0]])\n"
        "print('scipy.interpolate' in sys.modules, round(float(path(0.5)[0]), 6))\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stdout.split() == ["False", "True", "0.75"]  # the parabola 2s - s^2, done.stdout


def test_a_lent_name_resolves_on_use_and_dunders_are_not_lent() -> None:
    saved = {key: sys.modules.pop(key) for key in list(sys.modules) if key == "colorsys"}
    try:
        with deferred("colorsys", lend_names=True):
            from colorsys import rgb_to_hsv  # type: ignore[attr-defined]

            assert "deferred colorsys.rgb_to_hsv" in repr(rgb_to_hsv)
            assert not hasattr(sys.modules["colorsys"], "__path__")
        assert "colorsys" not in sys.modules
        assert rgb_to_hsv(1.0, 0.0, 0.0) == (0.0, 1.0, 1.0)
        assert rgb_to_hsv.__name__ == "rgb_to_hsv"
    finally:
        sys.modules.update(saved)
