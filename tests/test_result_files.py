"""Every system's result file through the one HDF5 writer and loader, and the one atomic write.

``tests/data/result_layouts.json`` is the structure (groups, datasets with dtype, shape and
filters, attribute names and types, the root attributes' values) of each schema's file as the
writers made it before they shared one writer: a file written now must have the same structure,
so that every result already on disk still loads.  A deliberate schema change bumps the schema's
version and rewrites the fixture (``python -m tests.test_result_files --write``).
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import h5py
import numpy as np
import pandas as pd
import pytest

from analysis.atomic import atomic_path, atomic_write_bytes, atomic_write_csv, atomic_write_text
from analysis.chain_fit import WaveFit
from analysis.packing import packing_stats
from analysis.results import (LINEAR_SCHEMA, PACKING_SCHEMA, SCHEMA, WAVES_SCHEMA, IncompleteResult,
                              is_complete, load_packing, load_run, load_waves_run, read_packing_parameters,
                              write_linear_run, write_packing, write_run, write_waves_run)
from analysis.signals import ChainSignal

LAYOUTS = Path(__file__).resolve().parent / "data" / "result_layouts.json"
PROV = {"grainsound_version": "0.0", "git_commit": "abc", "git_dirty": False, "lammps_version": "test",
        "python": "3", "numpy": "1", "h5py": "3", "created_utc": "2000-01-01T00:00:00+00:00"}
RNG_SEED = 7


def _fit() -> WaveFit:
    n = 12
    return WaveFit(k_hat=0.5, alpha_hat=0.01, c_hat=1.0, n_fit=n, j_first=2, j_last=13, k_residual=1e-3,
                   alpha_residual=2e-3, k_stderr=1e-4, alpha_stderr=2e-4, method="lockin", status="ok",
                   group_speed_hat=0.9, alpha_hat_spectral=0.011,
                   profile={"amplitude": np.linspace(1.0, 0.5, n), "phase": np.linspace(0.0, -3.0, n),
                            "used": np.arange(n) % 2 == 0})


def _chain_inputs() -> dict:
    rng = np.random.default_rng(RNG_SEED)
    time = np.linspace(0.0, 10.0, 30)
    x0 = np.arange(16, dtype=float)
    signal = ChainSignal(time=time, displacement=rng.normal(size=(30, 16)) * 1e-4, x0=x0, spacing=1.0,
                         omega_hat=0.5, gamma_hat=1.0, mode="continuous", duration=10.0)
    parameters = {"run_id": "continuous_w0.5_g1", "mode": "continuous", "omega_hat": 0.5, "gamma_hat": 1.0,
                  "n_grains": 16, "engine": "lammps", "phi_init": None}
    return dict(signal=signal, fit=_fit(), parameters=parameters,
                plan={"dt_hat": 0.01, "integrator_error": 0.0, "n_steps": 1000, "n_grains": 16},
                deck_text="# deck\nrun 1000\n", theory={"k_hat_lattice": 0.5, "alpha_hat_lattice": 0.01},
                run_info={"wall_seconds": 1.5, "n_steps": 1000}, prov=PROV,
                health={"finite_ok": True, "valid": True, "energy_residual": 1e-9})


def _linear_inputs() -> dict:
    parameters = {"run_id": "continuous_w0.5_g1", "mode": "continuous", "omega_hat": 0.5, "gamma_hat": 1.0,
                  "n_grains": 16, "engine": "linear", "amplitude": 1e-4}
    return dict(x0=np.arange(16, dtype=float), amplitude=np.exp(-0.5j * np.arange(16)), fit=_fit(),
                parameters=parameters, plan={"dt_hat": math.nan, "integrator_error": 0.0, "n_grains": 16},
                theory={"k_hat_lattice": 0.5, "alpha_hat_lattice": 0.01}, run_info={"wall_seconds": 0.1},
                prov=PROV, health={"finite_ok": True, "valid": True})


def _packing_inputs() -> dict:
    side = 4
    grid = np.stack(np.meshgrid(np.arange(side), np.arange(side), indexing="ij"), -1).reshape(-1, 2) + 0.5
    diameters = np.full(side * side, 1.01)
    lengths = np.array([side, side], float)
    stats, network, rattlers = packing_stats(grid, diameters, lengths)
    n = side * side
    parameters = {"run_id": "d2_p0.1_s1", "dimension": 2, "n_grains": n, "pressure_target": 0.1, "seed": 1,
                  "phi_init": None}
    return dict(parameters=parameters, positions=grid, diameters=diameters, masses=np.ones(n),
                types=np.ones(n, int), walls=np.zeros(n, int), box_lo=np.zeros(2), box_lengths=lengths,
                stats=stats, network=network, rattlers=rattlers, net_force=np.zeros((n, 2)),
                stress_lammps=np.arange(6.0), stress_after_check=np.arange(6.0) + 1,
                check={"ke_max_per_grain": 1e-21, "ke_mean_per_grain_max": 1e-22, "check_time": 10.0,
                       "pressure_after_check": 0.1},
                protocol={"cycles": json.dumps([{"cycle": 0}]), "wall_seconds": 2.0, "mpi_ranks": 1},
                decks={"packing.lmp": "# packing deck\n", "packing_check.lmp": "# check deck\n"}, prov=PROV)


def _waves_inputs() -> dict:
    rng = np.random.default_rng(RNG_SEED)
    n, frames = 16, 20
    parameters = {"run_id": "d2_p0.1_s1_w0.5_g1", "dimension": 2, "engine": "lammps", "mode": "continuous",
                  "omega_hat": 0.5, "gamma_hat": 1.0, "pressure": 0.1, "seed": 1, "packing_id": "d2_p0.1_s1",
                  "amplitude": 1e-4, "absorber_length": 5.0}
    return dict(parameters=parameters, plan={"dt_hat": 0.02, "integrator_error": 1e-6, "duration": 50.0},
                deck_text="# waves deck\n", packing={"packing_id": "d2_p0.1_s1", "n_grains": n, "pressure": 0.1},
                time=np.linspace(0.0, 50.0, frames), displacement=rng.normal(size=(frames, n)),
                grains={"x0": np.arange(n, dtype=float), "walls": np.zeros(n, int), "rattler": np.zeros(n, bool),
                        "amplitude_real": np.ones(n), "amplitude_imag": np.zeros(n), "used": np.ones(n, bool)},
                fit={"k_hat": 0.4, "alpha_hat": 0.02, "reliable": True, "reliability": "ok", "n_slabs": 4},
                slabs={"x": np.arange(4.0), "log_amplitude": -np.arange(4.0), "used": np.ones(4, bool)},
                theory={}, health={"finite_ok": True, "valid": True}, run_info={"wall_seconds": 3.0}, prov=PROV)


#: Each schema: (its public writer, its inputs, its public loader).
WRITERS = {
    SCHEMA: (write_run, _chain_inputs, load_run),
    LINEAR_SCHEMA: (write_linear_run, _linear_inputs, load_run),
    PACKING_SCHEMA: (write_packing, _packing_inputs, load_packing),
    WAVES_SCHEMA: (write_waves_run, _waves_inputs, load_waves_run),
}


def _dtype(dtype) -> str:
    info = h5py.check_string_dtype(dtype)
    if info is not None:
        return f"string({info.encoding}, {'variable' if info.length is None else info.length})"
    return dtype.str


def structure(path: Path) -> list[str]:
    """One line per group, dataset and attribute of an HDF5 file, sorted; root attribute values included."""
    lines = []
    with h5py.File(path, "r") as h5:
        def attributes(name: str, obj) -> None:
            for key in obj.attrs:
                aid = obj.attrs.get_id(key)
                line = f"{name}@{key}: {_dtype(aid.dtype)} {aid.shape}"
                if name == "/" and key != "complete":
                    value = obj.attrs[key]
                    value = value.item() if isinstance(value, np.generic) else value
                    line += f" = {value.decode() if isinstance(value, bytes) else value!r}"
                lines.append(line)

        def visit(name: str, obj) -> None:
            if isinstance(obj, h5py.Dataset):
                lines.append(f"/{name}: dataset {_dtype(obj.dtype)} {obj.shape} compression={obj.compression} "
                             f"shuffle={obj.shuffle}")
            else:
                lines.append(f"/{name}: group")
            attributes(f"/{name}", obj)

        attributes("/", h5)
        h5.visititems(visit)
    return sorted(lines)


def _write(schema: str, path: Path) -> Path:
    writer, inputs, _ = WRITERS[schema]
    return writer(path, **inputs())


@pytest.mark.parametrize("schema", sorted(WRITERS))
def test_written_file_has_the_layout_of_the_files_on_disk(schema, tmp_path):
    expected = json.loads(LAYOUTS.read_text())[schema]
    assert structure(_write(schema, tmp_path / "result.h5")) == expected


def test_chain_round_trip(tmp_path):
    inputs = _chain_inputs()
    back = load_run(_write(SCHEMA, tmp_path / "r.h5"))
    assert back.parameters == inputs["parameters"]
    assert back.deck == inputs["deck_text"]
    assert back.plan == inputs["plan"] and back.theory == inputs["theory"] and back.run == inputs["run_info"]
    assert back.health == inputs["health"] and back.provenance == PROV
    assert back.fit == inputs["fit"].scalars()
    signal = back.signal()
    np.testing.assert_array_equal(signal.displacement, inputs["signal"].displacement)
    np.testing.assert_array_equal(signal.time, inputs["signal"].time)
    assert signal.spacing == 1.0 and signal.duration == 10.0
    for key, value in inputs["fit"].profile.items():
        np.testing.assert_array_equal(back.profile()[key], value)


def test_linear_chain_round_trip(tmp_path):
    inputs = _linear_inputs()
    back = load_run(_write(LINEAR_SCHEMA, tmp_path / "r.h5"))
    assert back.engine == "linear" and back.parameters == inputs["parameters"] and back.deck == ""
    assert back.fit == inputs["fit"].scalars() and back.health == inputs["health"]
    x0, u = back.snapshot()
    np.testing.assert_array_equal(x0, inputs["x0"])
    np.testing.assert_array_equal(u, 1e-4 * inputs["amplitude"].real)
    with pytest.raises(ValueError, match="no time signal"):
        back.signal()


def test_packing_round_trip(tmp_path):
    inputs = _packing_inputs()
    path = _write(PACKING_SCHEMA, tmp_path / "packing.h5")
    back = load_packing(path)
    assert back.parameters == inputs["parameters"] == read_packing_parameters(path)
    assert back.dimension == 2 and back.check == inputs["check"] and back.protocol == inputs["protocol"]
    assert back.stats == {k: v for k, v in vars(inputs["stats"]).items() if k != "stress"}
    np.testing.assert_array_equal(back.stress, inputs["stats"].stress)
    np.testing.assert_array_equal(back.grains["positions"], inputs["positions"])
    np.testing.assert_array_equal(back.grains["rattler"], inputs["rattlers"])
    np.testing.assert_array_equal(back.contacts["pairs"], inputs["network"].pairs)
    np.testing.assert_array_equal(back.box_lengths, inputs["box_lengths"])
    with h5py.File(path, "r") as h5:
        np.testing.assert_array_equal(h5["stress"].attrs["after_check"], inputs["stress_after_check"])
        assert h5["protocol/packing.lmp"][()].decode() == inputs["decks"]["packing.lmp"]


def test_waves_round_trip(tmp_path):
    inputs = _waves_inputs()
    back = load_waves_run(_write(WAVES_SCHEMA, tmp_path / "r.h5"))
    assert back.parameters == inputs["parameters"] and back.packing == inputs["packing"]
    assert back.fit == inputs["fit"] and back.plan == inputs["plan"] and back.theory == {}
    assert back.health == inputs["health"] and back.run == inputs["run_info"] and back.provenance == PROV
    time, displacement = back.signal()
    np.testing.assert_array_equal(displacement, inputs["displacement"])
    np.testing.assert_array_equal(time, inputs["time"])
    assert back.grains()["amplitude"].dtype == np.complex128
    np.testing.assert_array_equal(back.slabs()["log_amplitude"], inputs["slabs"]["log_amplitude"])


@pytest.mark.parametrize("schema", sorted(WRITERS))
def test_each_loader_refuses_the_other_schemas_and_unfinished_files(schema, tmp_path):
    path = _write(schema, tmp_path / "result.h5")
    assert is_complete(path)
    for _, _, loader in WRITERS.values():
        if loader is not WRITERS[schema][2]:
            with pytest.raises(IncompleteResult, match="not a complete"):
                loader(path)
    with h5py.File(path, "a") as h5:
        h5.attrs["complete"] = False
    with pytest.raises(IncompleteResult, match="not a complete"):
        WRITERS[schema][2](path)
    assert not is_complete(path)


class Interrupted(RuntimeError):
    pass


def _no_trace_of(target: Path) -> None:
    assert not target.exists()
    assert list(target.parent.iterdir()) == [], "a temporary file was left behind"


@pytest.mark.parametrize("schema", sorted(WRITERS))
def test_interrupted_result_write_leaves_nothing(schema, tmp_path, monkeypatch):
    """An exception in the middle of an HDF5 write (at its third dataset) leaves no file."""
    writer, inputs, _ = WRITERS[schema]
    original = h5py.Group.create_dataset
    written = []

    def failing(self, name, *args, **kwargs):
        written.append(name)
        if len(written) == 3:
            raise Interrupted(name)
        return original(self, name, *args, **kwargs)

    monkeypatch.setattr(h5py.Group, "create_dataset", failing)
    target = tmp_path / "out" / "result.h5"
    target.parent.mkdir()
    with pytest.raises(Interrupted):
        writer(target, **inputs())
    _no_trace_of(target)


@pytest.mark.parametrize("write", ["text", "bytes", "csv", "path"])
def test_interrupted_atomic_write_leaves_no_file(write, tmp_path):
    folder = tmp_path / "out"
    folder.mkdir()
    target = folder / "table.csv"

    class Exploding:
        """Fails on conversion, after the temporary file was opened."""

        def __str__(self):
            raise Interrupted("mid-write")

    with pytest.raises((Interrupted, TypeError)):
        if write == "text":
            atomic_write_text(target, Exploding())
        elif write == "bytes":
            atomic_write_bytes(target, Exploding())
        elif write == "csv":
            atomic_write_csv(pd.DataFrame({"a": [Exploding()]}), target)
        else:
            with atomic_path(target) as tmp:
                tmp.write_text("half a tab")
                raise Interrupted("mid-write")
    _no_trace_of(target)


def test_atomic_write_replaces_a_previous_file_whole(tmp_path):
    target = tmp_path / "sub" / "a.txt"
    atomic_write_text(target, "first")
    with pytest.raises(Interrupted):
        with atomic_path(target) as tmp:
            tmp.write_text("second, half")
            raise Interrupted("mid-write")
    assert target.read_text() == "first"
    atomic_write_bytes(target, b"second")
    assert target.read_bytes() == b"second"
    atomic_write_csv(pd.DataFrame({"x": [0.1, 1 / 3]}), target)
    assert pd.read_csv(target)["x"].tolist() == [0.1, 1 / 3]
    assert sorted(p.name for p in target.parent.iterdir()) == ["a.txt"]


def write_layouts() -> None:
    """Rewrite the fixture from the current writers (only for a deliberate, versioned schema change)."""
    import tempfile

    with tempfile.TemporaryDirectory() as folder:
        out = {schema: structure(_write(schema, Path(folder) / f"{i}.h5")) for i, schema in enumerate(sorted(WRITERS))}
    LAYOUTS.parent.mkdir(exist_ok=True)
    LAYOUTS.write_text(json.dumps(out, indent=1, ensure_ascii=False) + "\n")


if __name__ == "__main__" and sys.argv[1:] == ["--write"]:
    write_layouts()
