"""The FCC's filters through the model cache: the same numbers as the python-control designs
they replaced, bit for bit, and no python-control in a lane once the cache is warm."""

from __future__ import annotations

import math
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import control
import numpy as np
import pytest

from bench.fcc.config import NotchConfig
from bench.fcc.filters import DiscreteFilter, notch_filter, washout_bandpass

CORNERS = [(0.5, 15.0, 0.005), (1.0, 10.0, 0.01), (0.3, 7.7, 0.002), (0.123456789, 3.14159, 0.005)]
NOTCHES = [(NotchConfig(60.0, 20.0, 0.1), 0.005), (NotchConfig(101.3, 33.3, 0.05), 0.002)]
INPUT = np.sin(np.linspace(0.0, 40.0, 400)) + 0.3 * np.cos(np.linspace(0.0, 170.0, 400))


@pytest.fixture
def cache(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    directory = tmp_path / "cache"
    monkeypatch.setenv("HILBENCH_CACHE_DIR", str(directory))
    return directory


def _reference(design: control.TransferFunction, dt: float, **sample: object) -> list[float]:
    """``INPUT`` through ``design`` as the filters discretised it with python-control before
    the cache, stepped with the filter's own arithmetic."""
    discrete = control.ss(control.sample_system(design, dt, **sample))
    a = np.asarray(discrete.A, dtype=np.float64)
    b = np.asarray(discrete.B, dtype=np.float64)[:, 0]
    c = np.asarray(discrete.C, dtype=np.float64)[0, :]
    d = float(np.asarray(discrete.D, dtype=np.float64)[0, 0])
    x = np.zeros(a.shape[0])
    out = []
    for u in INPUT.tolist():
        out.append(float(c @ x) + d * u)
        x = a @ x + b * u
    return out


def _run(filt: DiscreteFilter) -> list[float]:
    return [filt.update(u) for u in INPUT.tolist()]


@pytest.mark.parametrize(("washout", "cutoff", "dt"), CORNERS)
def test_washout_matches_the_python_control_design_bit_for_bit(
    cache: Path, washout: float, cutoff: float, dt: float
) -> None:
    s = control.tf("s")
    design = s / (s + washout) * cutoff / (s + cutoff)
    expected = _reference(design, dt, method="zoh")
    assert _run(washout_bandpass(washout, cutoff, dt)) == expected  # miss
    assert len(list(cache.glob("*.npz"))) == 1
    assert _run(washout_bandpass(washout, cutoff, dt)) == expected  # hit


@pytest.mark.parametrize(("notch", "dt"), NOTCHES)
def test_notch_matches_the_python_control_design_bit_for_bit(
    cache: Path, notch: NotchConfig, dt: float
) -> None:
    w = notch.freq_rad_s
    zeta = notch.width_rad_s / (2.0 * w)
    design = control.tf([1.0, 2.0 * notch.depth * zeta * w, w * w], [1.0, 2.0 * zeta * w, w * w])
    expected = _reference(design, dt, method="tustin", prewarp_frequency=w)
    assert _run(notch_filter(notch, dt, "laws.pitch.notch.freq")) == expected
    assert _run(notch_filter(notch, dt, "laws.pitch.notch.freq")) == expected
    assert len(list(cache.glob("*.npz"))) == 1


def test_method_step_and_prewarp_are_part_of_the_key(cache: Path) -> None:
    num, den = [1.0, 0.0], [1.0, 2.0]
    DiscreteFilter(num, den, 0.01)
    DiscreteFilter(num, den, 0.01)
    DiscreteFilter(num, den, 0.02)
    DiscreteFilter(num, den, 0.01, "tustin")
    DiscreteFilter(num, den, 0.01, "tustin", prewarp_rad_s=3.0)
    DiscreteFilter([1.0, 0.5], den, 0.01)
    assert len(list(cache.glob("*.npz"))) == 5


def test_a_filter_still_rejects_a_bad_step(cache: Path) -> None:
    from bench.errors import FccConfigError

    with pytest.raises(FccConfigError, match="dt_s"):
        DiscreteFilter([1.0], [1.0, 1.0], math.nan)


PROBE = textwrap.dedent(
    """
    import sys
    from bench.fcc.config import ControlLawConfig, NotchConfig, PitchLawConfig, YawLawConfig
    from bench.fcc.laws import ControlLaws
    from plant.state import Surfaces
    notch = NotchConfig(60.0, 20.0, 0.1)
    config = ControlLawConfig(pitch=PitchLawConfig(notch=notch), yaw=YawLawConfig(notch=notch))
    laws = ControlLaws(config, 0.005)
    laws.set_gain("SAS_R_WASH", 0.7)
    laws.update(0.01, 0.02, 0.03, Surfaces(), 20000.0)
    print([module for module in ("control", "scipy") if module in sys.modules])
    """
)


def test_a_warm_cache_builds_the_laws_without_python_control_or_scipy(cache: Path) -> None:
    def probe() -> str:
        done = subprocess.run(
            [sys.executable, "-c", PROBE],
            env=dict(os.environ, HILBENCH_CACHE_DIR=str(cache)),
            capture_output=True,
            text=True,
            timeout=120,
            check=True,
        )
        return done.stdout.strip()

    assert probe() == "['control', 'scipy']"
    assert len(list(cache.glob("*.npz"))) == 3  # one notch (pitch and yaw alike), two washouts
    assert probe() == "[]"
