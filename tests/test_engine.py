"""Engine settings (docs/performance.md): the deck variants of grainsound.common.deck_variants and the equivalence of
``pair gran/hooke`` with ``pair granular`` for grains of equal mass."""

from __future__ import annotations

import dataclasses
import subprocess

import numpy as np
import pytest

from grainsound.chain.plan import deck_variables, plan_chain_run
from grainsound.chain.validation import validation_run
from grainsound.common.decks import render_deck
from grainsound.common.deck_variants import OUTPUT_ITEMS, commands, gran_hooke_gamma, no_output_deck, set_neighbor, strip_output
from grainsound.common.lammps_shim import lmp_binary, new_instance
from tests.conftest import TEMPLATE

pytestmark = pytest.mark.lammps



def _chain_deck(omega=1.0, gamma=0.3, n_grains=80, periods=None, **override):
    run = dataclasses.replace(validation_run(omega, gamma), n_grains=n_grains)
    plan = plan_chain_run(run)
    values = {**deck_variables(run, plan), **override}
    if periods is not None:  # the first whole periods of the production run: the same deck, fewer steps
        n_steps = periods * plan.timestep.steps_per_period
        values.update(n_steps=n_steps, sample_start=n_steps // 2, thermo_every=n_steps)
    return render_deck(TEMPLATE.read_text(), values, source="test"), plan


def _run(text, folder):
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "in.lmp").write_text(text)
    binary, env = lmp_binary()
    subprocess.run([binary, "-in", "in.lmp", "-log", "log.lammps", "-screen", "none", "-nocite"], cwd=folder,
                   env=env, check=True)
    return folder


def _final(folder):
    return np.loadtxt(folder / "final.dump", skiprows=9)


def test_commands_keep_continuations_and_triple_quotes():
    text, _ = _chain_deck()
    cmds = commands(text)
    assert "".join(cmds) == text
    printed = [c for c in cmds if c.startswith('print           """step')]
    assert len(printed) == 1 and "u_next" in printed[0]
    assert any(c.startswith("if ") and "elif" in c for c in cmds)


def test_no_output_deck_writes_nothing_and_keeps_the_physics(tmp_path):
    text, _ = _chain_deck(periods=6)
    bare = no_output_deck(text)
    heads = [c.split()[:2] for c in commands(bare) if c.strip() and not c.lstrip().startswith("#")]
    assert not [h for h in heads if h[0] in ("dump", "dump_modify", "write_dump")]
    assert not [h for h in heads if h[0] == "fix" and h[1] in ("drive_log", "health", "health_log", "openings")]
    assert [c for c in commands(bare) if c.startswith("print")] == ['print           "GRAINSOUND_RUN_COMPLETE"\n']
    for line in ("pair_style      granular", "fix             drive driven move", "run             ${n_steps}",
                 "timestep        ${dt}"):
        assert line in bare
    folder = _run(bare, tmp_path / "bare")
    assert sorted(p.name for p in folder.iterdir()) == ["in.lmp", "log.lammps"]
    with pytest.raises(ValueError, match="unknown output items"):
        strip_output(text, ["signal"])
    for item in OUTPUT_ITEMS:  # every single-item variant is a valid deck
        _run(strip_output(text, [item]), tmp_path / item.replace(" ", "_"))


def test_set_neighbor_replaces_only_what_is_given():
    text, _ = _chain_deck()
    out = set_neighbor(text, skin=0.1, style="nsq", every=10, check="no")
    assert "neighbor 0.1 nsq\n" in out
    assert "neigh_modify delay 0 every 10 check no\n" in out
    assert set_neighbor(text).count("neighbor") == text.count("neighbor")


def test_gran_hooke_gamma_is_twice_gamma_over_mass():
    assert gran_hooke_gamma(0.7, 1.0) == 1.4
    assert gran_hooke_gamma(3.0, 2.0) == 3.0


def test_gran_hooke_chain_is_the_granular_chain_to_rounding(tmp_path):
    """The production chain deck (γ̂ = 0.3 and 40) with ``pair gran/hooke`` γ_n = 2γ̂: the same
    trajectory to rounding.

    Tolerance: the two styles evaluate the same F = κ(d − r) − γ v_n in a different order, and r is the
    difference of two positions of up to |x|max ≈ 71 d, whose ulp u = 1.4e-14 d is far above the ulp of
    the force itself.  One style's overlap therefore differs from the other's by O(u), and so do the
    forces (κ = 1) and, through Δt̂ Σ F, the velocities; a linear stable chain does not amplify this.
    Measured: 1.5 u (x), 0.8 u (v), 1.9 u (f) after 6 periods; bound 8 u.  A factor-2 error in γ_n
    changes the forces by > 1e-7 (the negative control below: γ_n = γ̂), 10⁶ u.
    """
    assert deck_variables(validation_run(1.0, 0.3))["contact_model"] == "gran/hooke"  # the default
    for gamma in (0.3, 40.0):
        a = _final(_run(_chain_deck(gamma=gamma, periods=6, contact_model="granular")[0], tmp_path / f"granular_{gamma}"))
        b = _final(_run(_chain_deck(gamma=gamma, periods=6, contact_model="gran/hooke")[0], tmp_path / f"hooke_{gamma}"))
        # the wrong conversion (γ_n = γ, i.e. gran/hooke given γ̂ unconverted) must be seen
        wrong = _chain_deck(gamma=gamma, periods=6, contact_model="gran/hooke", mass=2.0)[0].replace(
            "set             type 1 mass ${mass}", "set             type 1 mass 1.0")
        c = _final(_run(wrong, tmp_path / f"hooke_wrong_{gamma}"))
        assert np.array_equal(a[:, 0], b[:, 0])
        dx, dv, df = (np.max(np.abs(a[:, i] - b[:, i])) for i in (2, 3, 4))
        print(f"γ̂ = {gamma}: max |Δx| {dx:.2e}, |Δv| {dv:.2e}, |Δf| {df:.2e}, "
              f"max |f| {np.max(np.abs(a[:, 4])):.2e}")
        ulp = np.spacing(np.max(np.abs(a[:, 2])))
        assert dx <= 8 * ulp and dv <= 8 * ulp and df <= 8 * ulp
        assert np.max(np.abs(a[:, 4] - c[:, 4])) > 1e-7


PACKING_2D = """
units lj
dimension 2
atom_style sphere
atom_modify map array
boundary p p p
comm_modify vel yes
newton off
region box block 0 {L} 0 {L} -0.5 0.5
create_box 2 box
create_atoms 1 random 100 4711 NULL overlap 0.3
create_atoms 2 random 100 4712 NULL overlap 0.3
velocity all create 1.0e-4 4713 dist gaussian
set type 1 diameter 1.0
set type 2 diameter 1.4
set type 1 mass 1.0
set type 2 mass {m2}
{pair}
neighbor 0.3 bin
neigh_modify delay 0 every 1 check yes
timestep 0.01
fix integrate all nve
fix planar all enforce2d
"""


def _packing_forces(tmp_path, pair, m2, steps):
    n, side = 200, 15.0  # φ ≈ 1.0 with these diameters: every grain overlaps several others
    lmp = new_instance(["-screen", "none", "-log", "none", "-nocite"])
    try:
        lmp.commands_string(PACKING_2D.format(L=side, pair=pair, m2=m2))
        lmp.command(f"run {steps}")
        ids = np.array(lmp.numpy.extract_atom("id")[:n])
        order = np.argsort(ids)
        return np.array(lmp.numpy.extract_atom("f")[:n, :2])[order], np.array(lmp.numpy.extract_atom("x")[:n, :2])[order]
    finally:
        lmp.close()


@pytest.mark.parametrize("gamma", [0.5, 5.0])
def test_gran_hooke_packing_is_granular_for_equal_masses_only(tmp_path, gamma):
    """A 2D overlapping packing (200 discs, 15 d box) with moving grains: forces at setup and after 200
    steps agree to rounding for equal masses, and differ at the dashpot's order for masses 1 and 2 (the
    reduced mass is then not m/2 for every contact: the two laws are different physics).

    Tolerance as for the chain: the overlaps come from positions up to 15 d, ulp u = 1.8e-15; measured
    ≤ 1.6 u on forces and 1 u on positions; bound 1e-13 ≈ 56 u, 10⁹ below the dashpot's share."""
    granular = f"pair_style granular\npair_coeff * * hooke 1.0 {gamma!r} tangential linear_nohistory 0.0 0.0 damping velocity"
    hooke = f"pair_style gran/hooke 1.0 0.0 {gran_hooke_gamma(gamma, 1.0)!r} 0.0 0.0 0\npair_coeff * *"
    for steps in (0, 200):
        fa, xa = _packing_forces(tmp_path, granular, 1.0, steps)
        fb, xb = _packing_forces(tmp_path, hooke, 1.0, steps)
        scale = np.max(np.abs(fa))
        print(f"γ̂ = {gamma}, {steps} steps: max |Δf| {np.max(np.abs(fa - fb)):.2e} of max |f| {scale:.2e}, "
              f"max |Δx| {np.max(np.abs(xa - xb)):.2e}")
        assert scale > 0.1
        assert np.max(np.abs(fa - fb)) <= 1e-13
        assert np.max(np.abs(xa - xb)) <= 1e-13
    fa, _ = _packing_forces(tmp_path, granular, 2.0, 200)
    fb, _ = _packing_forces(tmp_path, hooke, 2.0, 200)
    assert np.max(np.abs(fa - fb)) > 1e-4


def test_contact_model_is_a_whitelisted_word():
    from grainsound.common.decks import DeckError
    with pytest.raises(DeckError, match="contact_model"):
        _chain_deck(contact_model="gran/hooke\nshell rm -rf /")


def test_waves_no_output_deck_writes_nothing_and_keeps_the_physics():
    """The waves benchmark's variants (scripts/benchmarks/waves_overhead.py): the bare deck has no dump,
    no contact check, no wall force and no final files, and the same physics lines as the template;
    removing one item leaves the others.  (Each variant ran through LAMMPS in the benchmark.)"""
    from grainsound.common.deck_variants import WAVES_OUTPUT_ITEMS, strip_waves_output, waves_no_output_deck

    def live(deck: str) -> str:  # the commands without comments
        return "".join(line.split("#")[0] + "\n" for line in deck.splitlines())

    text = (TEMPLATE.parent / "waves.lmp").read_text()
    bare = live(waves_no_output_deck(text))
    heads = [c.split()[:2] for c in commands(bare) if c.strip() and not c.lstrip().startswith("#")]
    assert not [h for h in heads if h[0] in ("dump", "dump_modify", "write_dump")]
    assert "contact/atom" not in bare and "wall_force.txt" not in bare and "contacts.txt" not in bare
    assert "thermo          0\n" in bare and "c_nchanged" not in bare
    for line in ("pair_coeff      * * hooke ${kappa} ${gamma}", "fix             integrate bulk nve",
                 "fix             absorb_${islab} slab_${islab} viscous ${slab_gamma}", "run             ${n_steps}",
                 "timestep        ${dt}", '"fix            drive left move variable v_ux v_zero NULL v_vx v_zero NULL"'):
        assert line in bare and line in live(text)
    quiet = live(strip_waves_output(text, ["signal dump"]))
    assert "signal.dump" not in quiet and "contact/atom" in quiet and "wall_force.txt" in quiet
    assert "final.dump" in quiet and "f_ncmax" in quiet
    no_check = live(strip_waves_output(text, ["contact check"]))
    assert "contact/atom" not in no_check and "f_ncmax" not in no_check and "signal.dump" in no_check
    with pytest.raises(ValueError, match="unknown output items"):
        strip_waves_output(text, ["signal"])
    assert set(WAVES_OUTPUT_ITEMS) == {"signal dump", "contact check", "wall force", "thermo", "final files"}
