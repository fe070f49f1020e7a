"""The contact law LAMMPS applies: F = κδ − γ v_n, with v at the half step (via the import shim)."""

import numpy as np
import pytest

from grainsound.common.lammps_shim import new_instance

pytestmark = pytest.mark.lammps

TWO_GRAINS = """
units lj
atom_style sphere
atom_modify map array
boundary f f f
comm_modify vel yes
region box block -2 3 -1 1 -1 1
create_box 1 box
create_atoms 1 single 0.0 0 0
create_atoms 1 single {gap} 0 0
set atom * diameter 1.0
set atom * mass 1.0
pair_style granular
pair_coeff * * hooke {kappa} {gamma} tangential linear_nohistory 0.0 0.0 damping velocity
velocity all set 0 0 0
set atom 1 vx {v1}
set atom 2 vx {v2}
timestep {dt}
fix integrate all nve
"""


@pytest.mark.parametrize("kappa,gamma,v1,v2", [(1.0, 0.3, 0.1, -0.02), (2.5, 0.0, 0.05, 0.0),
                                               (1.0, 40.0, -0.01, 0.03)])
def test_two_grain_force_is_spring_plus_dashpot(kappa, gamma, v1, v2):
    gap, dt = 0.9, 1e-3
    lmp = new_instance(["-screen", "none", "-log", "none", "-nocite"])
    try:
        lmp.commands_string(TWO_GRAINS.format(gap=gap, kappa=kappa, gamma=gamma, v1=v1, v2=v2, dt=dt))
        lmp.command("run 0")
        f0 = np.array(lmp.numpy.extract_atom("f")[:2, 0])
        # Setup force: overlap δ = d − r, normal velocity v_n = v2 − v1 (positive = separating).
        delta, vn = 1.0 - gap, v2 - v1
        expected = kappa * delta - gamma * vn
        # Exact arithmetic of one product and one sum: agreement to a few ulps.
        assert f0[1] == pytest.approx(expected, rel=1e-13, abs=1e-16)
        assert f0[0] == pytest.approx(-expected, rel=1e-13, abs=1e-16)
        x_before = np.array(lmp.numpy.extract_atom("x")[:2, 0])
        lmp.command("run 1")
        x = np.array(lmp.numpy.extract_atom("x")[:2, 0])
        f1 = np.array(lmp.numpy.extract_atom("f")[:2, 0])
        # The force at step 1 uses positions at t1 and the half-step velocity v(t½) = Δx/Δt.
        v_half = (x - x_before) / dt
        expected = kappa * (1.0 - (x[1] - x[0])) - gamma * (v_half[1] - v_half[0])
        assert f1[1] == pytest.approx(expected, rel=1e-9)
    finally:
        lmp.close()


def test_shim_reports_granular_package():
    lmp = new_instance(["-screen", "none", "-log", "none", "-nocite"])
    try:
        assert lmp.has_package("GRANULAR")
        assert lmp.version() >= 20250722
    finally:
        lmp.close()
