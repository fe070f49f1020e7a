"""Numerical health of a run: energy balance, recomputation of the LAMMPS sums, contact openings, NaN."""

from __future__ import annotations

import dataclasses
import math
import shutil

import numpy as np
import pytest

from analysis.health import ENERGY_RTOL, read_dump_frame, read_energy
from analysis.results import load_run, summary_row
from analysis.signals import read_dump_positions
from grainsound.chain.jobs import extract_run
from grainsound.common.timestep import plan_timestep
from tests.conftest import chain_files, make_run, run_points

pytestmark = pytest.mark.lammps

#: Both drives, undamped to strongly damped (short chains: the balance holds at any length).
BALANCE_CASES = [make_run(1.0, 1.0, n_grains=120), make_run(0.5, 0.0, n_grains=120),
                 make_run(1.5, 10.0, n_grains=60),
                 # 8 frames per period, strongly damped: the health stride keeps 32 samples per period
                 # (with the frame stride the sampled residual was 2.8e-6 here, above ENERGY_RTOL)
                 dataclasses.replace(make_run(1.3, 40.0, n_grains=150), samples_per_period=8),
                 dataclasses.replace(make_run(0.8, 0.3, mode="pulse", n_grains=150), pulse_cycles=2.0,
                                     pulse_peak_factor=2.0)]


def _every_step(omega, gamma, amplitude=1e-4):
    """A short pulse run recorded at every step from step 0 (tolerance 10⁻² keeps it small)."""
    tol = 1e-2
    per_period = plan_timestep(omega, gamma, tol, 8, corrected=False).steps_per_period  # a pulse: uncorrected
    run = make_run(omega, gamma, mode="pulse", n_grains=60, amplitude=amplitude)
    return dataclasses.replace(run, pulse_cycles=1.0, pulse_peak_factor=2.0, samples_per_period=per_period,
                               tolerance=tol)


EVERY_STEP = _every_step(1.0, 0.3)
#: Drive amplitude five times the static overlap: the first contacts must open.
OPENING = dataclasses.replace(_every_step(1.0, 0.3, amplitude=0.5), name="opening")


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    base = tmp_path_factory.mktemp("health")
    runs = BALANCE_CASES + [EVERY_STEP]
    out = run_points(runs, base)
    out["opening"] = run_points([OPENING], base / "opening")[OPENING.run_id]
    return out


@pytest.mark.parametrize("run", BALANCE_CASES, ids=lambda r: r.run_id)
def test_energy_balance_closes_to_round_off(results, run):
    gamma = run.gamma_hat
    h = load_run(results[run.run_id]).health
    # W, D and ΔK + ΔŨ are measured independently; the identity is exact, so only round-off is left
    # (≈ 10⁻⁹ relative for A = 10⁻⁴, see analysis.health).  A bookkeeping slip of O(Δt) would be ≥ 10⁻⁴.
    assert h["energy_ok"] and h["valid"] and h["finite_ok"]
    assert h["energy_residual"] < ENERGY_RTOL
    assert h["drive_work"] > 0
    if gamma > 0:
        assert h["dashpot_loss"] > 0.01 * h["drive_work"]
    else:
        assert h["dashpot_loss"] == 0
    assert h["contacts_opened"] == 0 and h["contacts_opened_recorded"] == 0


def _positions(folder):
    _, _, x = read_dump_positions(folder / "signal.dump")
    return x


def test_lammps_sums_equal_a_recomputation_from_every_step(results):
    """W and D accumulated inside LAMMPS equal the same sums rebuilt from positions recorded every step."""
    folder = results[EVERY_STEP.run_id].parent
    params = load_run(folder / "result.h5")
    dt, gamma = params.plan["dt_hat"], EVERY_STEP.gamma_hat
    assert params.plan["sample_every"] == 1 and params.plan["sample_start"] == 0
    x = _positions(folder)                        # steps 0..N, float64 exactly as LAMMPS held them
    # x^{N+1} from the end state: x^N + Δt v^{N+1/2} (v^{N+1/2} = v^N + Δt f^N/2m); the driven grain's u^{N+1}
    final, energy = read_dump_frame(folder / "final.dump"), read_energy(folder / "energy.txt")
    x_next = final[:, 2] + dt * (final[:, 3] + 0.5 * dt * final[:, 4])
    x_next[0], x_next[-1] = energy["u_next"], final[-1, 2]
    x = np.vstack([x, x_next])
    half = np.diff(x, axis=0) / dt                 # v^{n+1/2}, n = 0..N (driven grain: its fix move velocity)
    rate = half[:, :-1] - half[:, 1:]              # compression rate of each contact at n+1/2
    a, b = rate[:-1], rate[1:]                     # n-1/2 and n+1/2 for n = 1..N
    dashpot = dt * gamma * np.sum(a * (a + b) / 2)
    force_on_2 = (1.0 - (x[1:-1, 1] - x[1:-1, 0])) + gamma * rate[:-1, 0]   # F^n = κδ + γ a, n = 1..N
    work = np.sum(force_on_2 * (x[2:, 0] - x[:-2, 0]) / 2)
    h = params.health
    # positions ≤ 60 d carry 10⁻¹⁴ d of round-off: ~10⁻⁹ relative in these velocities; 10⁻⁶ is the
    # balance tolerance.  A sum taken at the wrong half step would be off by O(ω̂Δt) ≈ 4·10⁻².
    assert h["dashpot_loss"] == pytest.approx(dashpot, rel=1e-6)
    assert h["drive_work"] == pytest.approx(work, rel=1e-6)
    assert dashpot > 0.01 * work > 0


def test_opened_contacts_are_counted_and_flag_the_run(results):
    folder = results["opening"].parent
    x = _positions(folder)
    # independent count from the recorded positions (every step from step 0): overlap d − r ≤ 0
    expected = int(np.count_nonzero(np.diff(x[1:], axis=1) >= 1.0))
    h = load_run(folder / "result.h5").health
    assert expected > 0
    assert h["contacts_opened"] == expected == h["contacts_opened_recorded"]
    assert not h["valid"]
    row = summary_row(load_run(folder / "result.h5"))
    assert row["contacts_opened"] == expected and not row["valid"]


def test_non_finite_signal_gives_an_invalid_row_with_no_numbers(results, tmp_path):
    src = results[make_run(1.0, 1.0, n_grains=120).run_id].parent
    folder = tmp_path / src.name
    shutil.copytree(src, folder)
    lines = (folder / "signal.dump").read_text().splitlines()
    atom_line = next(i for i in range(len(lines) - 1, 0, -1) if lines[i].startswith("60 "))
    fields = lines[atom_line].split()
    fields[2] = "nan"                                # one coordinate of grain 60 in the last frame
    lines[atom_line] = " ".join(fields)
    (folder / "signal.dump").write_text("\n".join(lines) + "\n")
    extract_run(folder / "params.json", folder / "run.json", folder / "in.chain.lmp", **chain_files(folder),
                result=folder / "result.h5")
    result = load_run(folder / "result.h5")
    assert not result.health["finite_ok"] and not result.health["valid"]
    row = summary_row(result)
    assert row["fit_status"].startswith("invalid")
    for key in ("k_hat", "alpha_hat", "c_hat", "k_rel_err", "alpha_rel_err"):
        assert math.isnan(row[key]), key
    # the untouched run is finite and valid
    assert summary_row(load_run(src / "result.h5"))["valid"]


#: Continuous drive, sampled health (stride > 1), undamped, amplitude just large enough that the
#: driven contact opens for a few steps between samples (a reviewer's counterexample: with γ̂ = 0
#: an opening leaves the energy balance intact, so only the every-step count can flag it).
#: Uncorrected dashpot: its finer step (128 per period) keeps a health stride of 4; the corrected one
#: runs ω̂ = 1 at 32 steps per period, i.e. every step, which is not the path under test.
MARGINAL = dataclasses.replace(make_run(1.0, 0.0, n_grains=150, amplitude=0.092), name="marginal",
                               dashpot_correction=False)


def test_an_opening_between_health_samples_is_still_counted(tmp_path):
    result = load_run(run_points([MARGINAL], tmp_path)[MARGINAL.run_id])
    assert result.plan.get("health_every", 1) > 1, result.plan  # the sampled path is the one tested
    h = result.health
    assert h["contacts_opened"] > 0, h
    assert not h["valid"]


def test_energy_ok_fails_when_the_record_is_off_by_1e_5(results, tmp_path):
    """Negative control for the balance itself: the drive work LAMMPS recorded (its health.txt
    samples when the sums are sampled, else energy.txt), perturbed by 1e-5 relative (ten times the
    flag's 1e-6), must fail ``energy_ok``; unperturbed it passes."""
    import shutil

    from analysis.health import assess
    from analysis.signals import ChainSignal

    src = results[make_run(1.0, 1.0, n_grains=120).run_id].parent
    folder = tmp_path / "perturbed"
    shutil.copytree(src, folder)
    result = load_run(folder / "result.h5")
    signal = ChainSignal.from_run_folder(folder, result.parameters, result.plan["dt_hat"], result.plan["duration"])
    files = {k: v for k, v in chain_files(folder).items() if k != "signal"}
    assert assess(signal, result.fit, result.parameters, result.plan, **files).energy_ok
    if int(result.plan.get("health_every", 1)) > 1:
        path, lines = folder / "health.txt", (folder / "health.txt").read_text().splitlines()
        out = []
        for line in lines:
            cols = line.split()
            if cols and not line.startswith("#"):
                cols[1] = repr(float(cols[1]) * (1 + 1e-5))
                line = " ".join(cols)
            out.append(line)
    else:
        path, lines = folder / "energy.txt", (folder / "energy.txt").read_text().splitlines()
        out = [f"drive_work {float(line.split()[1]) * (1 + 1e-5)!r}" if line.startswith("drive_work ") else line
               for line in lines]
    assert out != lines
    path.write_text("\n".join(out) + "\n")
    bad = assess(signal, result.fit, result.parameters, result.plan, **files)
    assert not bad.energy_ok and not bad.valid
