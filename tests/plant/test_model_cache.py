"""The disk cache of discretised models: exact, keyed on what it depends on, never in the way.

Every test points ``HILBENCH_CACHE_DIR`` at its own ``tmp_path`` (the suite's conftest points
it at a throwaway directory for everything else).
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import control
import numpy as np
import pytest

from plant.aircraft import load_aircraft
from plant.aircraft_plant import AircraftPlant, combined_a_b, combined_state_space
from plant.discrete import zoh_discretise
from plant.model_cache import cache_dir, cache_key, cached_state_space
from plant.state import Surfaces

DT = 0.001
SHIPPED = ("combat_seed", "combat_book", "boeing747_cruise")


@pytest.fixture
def cache(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    directory = tmp_path / "cache"
    monkeypatch.setenv("HILBENCH_CACHE_DIR", str(directory))
    return directory


def _continuous(name: str = "combat_seed") -> tuple[np.ndarray, ...]:
    a, b, _ = combined_a_b(load_aircraft(name))
    n, m = b.shape
    return a, b, np.eye(n), np.zeros((n, m))


def _fresh(continuous: tuple[np.ndarray, ...], dt: float) -> tuple[np.ndarray, ...]:
    """What python-control gives, with no cache anywhere near."""
    discrete = control.ss(*continuous).sample(dt, method="zoh")
    return tuple(
        np.asarray(m, dtype=np.float64) for m in (discrete.A, discrete.B, discrete.C, discrete.D)
    )


def _assert_bit_identical(ours: tuple[np.ndarray, ...], expected: tuple[np.ndarray, ...]) -> None:
    assert len(ours) == len(expected)
    for mine, theirs in zip(ours, expected, strict=True):
        assert mine.dtype == np.float64 and mine.shape == theirs.shape
        assert mine.tobytes() == theirs.tobytes()


def _entries(directory: Path) -> list[Path]:
    return sorted(directory.glob("*.npz"))


def _no_compute() -> tuple[np.ndarray, ...]:
    raise AssertionError("computed although the entry is cached")


@pytest.mark.parametrize("name", SHIPPED)
@pytest.mark.parametrize("dt", [DT, 0.002, 1.0 / 300.0])
def test_a_hit_is_bit_identical_to_a_fresh_discretisation(
    cache: Path, name: str, dt: float
) -> None:
    continuous = _continuous(name)
    expected = _fresh(continuous, dt)
    _assert_bit_identical(zoh_discretise(*continuous, dt), expected)  # miss: computed, stored
    assert len(_entries(cache)) == 1
    _assert_bit_identical(zoh_discretise(*continuous, dt), expected)  # hit: read back
    recipe = f"zoh dt={dt!r}"
    _assert_bit_identical(cached_state_space(recipe, continuous, _no_compute), expected)
    # and the same as sampling the StateSpace that design code builds with python-control
    system, _ = combined_state_space(load_aircraft(name))
    _assert_bit_identical(expected, _fresh((system.A, system.B, system.C, system.D), dt))


def test_plants_built_cold_and_warm_step_bit_for_bit_alike(cache: Path) -> None:
    aircraft = load_aircraft("combat_seed")
    surfaces = Surfaces(0.01, -0.005, 0.002)

    def fly() -> np.ndarray:
        plant = AircraftPlant(aircraft, DT)
        plant.reset({"w": 1.0, "p": 0.1})
        for _ in range(500):
            plant.advance(DT, surfaces)
        return np.array([*plant.x, plant.state.ax, plant.state.nz_g])

    cold = fly()
    assert len(_entries(cache)) == 1
    assert fly().tobytes() == cold.tobytes()


def test_different_steps_and_different_matrices_are_different_entries(cache: Path) -> None:
    continuous = _continuous()
    a, b, c, d = continuous
    nudged = a.copy()
    nudged[0, 0] = np.nextafter(nudged[0, 0], 0.0)  # one ulp
    keys = {
        cache_key(f"zoh dt={DT!r}", continuous),
        cache_key(f"zoh dt={0.002!r}", continuous),
        cache_key(f"zoh dt={np.nextafter(DT, 1.0)!r}", continuous),
        cache_key(f"zoh dt={DT!r}", (nudged, b, c, d)),
        cache_key(f"zoh dt={DT!r}", (a, b, c[:3], d[:3])),
        cache_key(f"zoh dt={DT!r}", (a, b.reshape(-1, 1), c, d)),  # same bytes, other shape
        cache_key(f"tustin dt={DT!r}", continuous),
    }
    assert len(keys) == 7
    assert cache_key(f"zoh dt={DT!r}", continuous) == cache_key(f"zoh dt={DT!r}", continuous)
    zoh_discretise(*continuous, DT)
    zoh_discretise(*continuous, 0.002)
    zoh_discretise(nudged, b, c, d, DT)
    assert len(_entries(cache)) == 3
    _assert_bit_identical(zoh_discretise(nudged, b, c, d, DT), _fresh((nudged, b, c, d), DT))


@pytest.mark.parametrize(
    "damage",
    ["empty", "garbage", "truncated", "wrong arrays", "inconsistent shapes", "integers", "npy"],
)
def test_a_corrupt_entry_is_computed_again_and_replaced(cache: Path, damage: str) -> None:
    continuous = _continuous()
    expected = _fresh(continuous, DT)
    zoh_discretise(*continuous, DT)
    (entry,) = _entries(cache)
    good = entry.read_bytes()
    if damage == "empty":
        entry.write_bytes(b"")
    elif damage == "garbage":
        entry.write_bytes(os.urandom(777))
    elif damage == "truncated":
        entry.write_bytes(good[: len(good) // 2])
    elif damage == "wrong arrays":
        np.savez(entry, x=expected[0])
    elif damage == "inconsistent shapes":
        np.savez(entry, a=expected[0], b=expected[1][:2], c=expected[2], d=expected[3])
    elif damage == "integers":
        np.savez(entry, **{k: m.astype(np.int64) for k, m in zip("abcd", expected, strict=True)})
    else:
        with entry.open("wb") as file:
            np.save(file, expected[0])
    _assert_bit_identical(zoh_discretise(*continuous, DT), expected)
    assert _entries(cache) == [entry]  # replaced in place, no temporary file left
    _assert_bit_identical(cached_state_space(f"zoh dt={DT!r}", continuous, _no_compute), expected)


def test_an_unwritable_cache_directory_only_costs_the_caching(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    blocker = tmp_path / "not-a-directory"
    blocker.write_text("a file where the cache's parent should be")
    monkeypatch.setenv("HILBENCH_CACHE_DIR", str(blocker / "cache"))  # unwritable even for root
    continuous = _continuous()
    with pytest.warns(RuntimeWarning, match="cannot write the model cache"):
        ours = zoh_discretise(*continuous, DT)
    _assert_bit_identical(ours, _fresh(continuous, DT))
    with pytest.warns(RuntimeWarning):
        plant = AircraftPlant(load_aircraft("combat_book"), DT)
    plant.advance(DT, Surfaces(0.01))
    assert plant.state.q != 0.0
    assert blocker.read_text().startswith("a file")


def test_a_failed_write_leaves_no_temporary_file(
    cache: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    def full_disk(*args: object, **kwargs: object) -> None:
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(np, "savez", full_disk)
    continuous = _continuous()
    with pytest.warns(RuntimeWarning, match="No space left"):
        ours = zoh_discretise(*continuous, DT)
    _assert_bit_identical(ours, _fresh(continuous, DT))
    assert list(cache.iterdir()) == []


def test_the_cache_directory_follows_the_environment(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("HILBENCH_CACHE_DIR", str(tmp_path / "explicit"))
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert cache_dir() == tmp_path / "explicit"
    monkeypatch.delenv("HILBENCH_CACHE_DIR")
    assert cache_dir() == tmp_path / "xdg" / "hilbench"
    monkeypatch.setenv("XDG_CACHE_HOME", "relative/ignored")
    assert cache_dir() == tmp_path / "home" / ".cache" / "hilbench"
    monkeypatch.delenv("XDG_CACHE_HOME")
    assert cache_dir() == tmp_path / "home" / ".cache" / "hilbench"


PROBE = textwrap.dedent(
    """
    import sys
    from plant.aircraft import load_aircraft
    from plant.aircraft_plant import AircraftPlant
    from plant.state import Surfaces
    for name in {names!r}:
        plant = AircraftPlant(load_aircraft(name), {dt!r})
        plant.advance({dt!r}, Surfaces(0.01))
    print([module for module in ("control", "scipy") if module in sys.modules])
    """
)


def _probe(cache: Path, names: tuple[str, ...]) -> str:
    env = dict(os.environ, HILBENCH_CACHE_DIR=str(cache))
    done = subprocess.run(
        [sys.executable, "-c", PROBE.format(names=names, dt=DT)],
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
        check=True,
    )
    return done.stdout.strip()


def test_a_warm_cache_builds_plants_without_python_control_or_scipy(cache: Path) -> None:
    assert _probe(cache, SHIPPED) == "['control', 'scipy']"  # cold: discretised
    assert len(_entries(cache)) == len(SHIPPED)
    assert _probe(cache, SHIPPED) == "[]"  # warm: read back


def test_the_run_path_imports_neither_python_control_nor_scipy() -> None:
    probe = (
        "import sys\n"
        "import bench.runner.run, bench.lanes.process_lane, plant.modes\n"
        "print([m for m in ('control', 'scipy') if m in sys.modules])\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", probe], capture_output=True, text=True, timeout=120, check=True
    )
    assert done.stdout.strip() == "[]"


def test_an_entry_is_read_once_per_process_and_shared_read_only(cache: Path) -> None:
    continuous = _continuous()
    computed: list[int] = []

    def compute() -> tuple[np.ndarray, ...]:
        computed.append(1)
        return _fresh(continuous, DT)

    cached_state_space("zoh dt=0.001 shared", continuous, compute)  # computed and stored
    (entry,) = _entries(cache)
    first = cached_state_space("zoh dt=0.001 shared", continuous, compute)  # read from disk
    entry.unlink()  # the second rig of a run does not go back to the disk for it
    second = cached_state_space("zoh dt=0.001 shared", continuous, compute)
    assert computed == [1]
    assert all(a is b for a, b in zip(first, second, strict=True))
    with pytest.raises(ValueError, match="read-only"):
        first[0][0, 0] = 1.0
    _assert_bit_identical(second, _fresh(continuous, DT))
