"""Cropped waves runs: a LAMMPS run simulates only the part of the channel its fit and absorber need.

A continuously driven wave decays as e^{−α̂x} from the driven wall; beyond the point where it has
fallen far below anything the extraction can fit, the rest of the channel only costs atom-steps (and
the transit time of the schedule, which follows the window).  ``waves.crop: auto`` (the default)
plans, from the plane-wave estimate of α̂ that sizes the absorber (:mod:`analysis.absorber`), a cut
x_cut such that the wave reaches the absorber's entrance at most ``CROP_AMPLITUDE_FLOOR`` of its wall
amplitude even if the true α̂ were only ``CROP_ALPHA_FRACTION`` of the estimate.  The grains beyond
x_cut are left out and the bulk grains of the last ``wall_thickness`` before it become the new right
wall, frozen at rest as the packing's own walls are (a slab cut from the same packing, so the kept
grains' static equilibrium is exactly the full packing's); the absorber sits in front of it, the fit
window ends at the absorber, and the schedule follows the shorter window (docs/waves.md, 'Cropped runs').

Everything about a run's grains then reads the cropped packing (:func:`packing_for_run`): the deck's
data file (:func:`grainsound.packing.data.write_cropped_data`, the packing's own atoms with their ids), the start state, the
extraction, the health checks and the linear model the run is held to.  A plan without a crop reads
the packing as it is.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace
import numpy as np

from analysis.results import PackingResult

__all__ = ["CROP_AMPLITUDE_FLOOR", "CROP_ALPHA_FRACTION", "CROP_MAX_KEPT", "CROPS", "CropPlan", "plan_crop",
           "crop_packing", "packing_for_run"]

#: The plane-wave estimate's amplitude at the absorber's entrance, relative to the wall's: far below the
#: 1e-3 steadiness floor of a LAMMPS window, so a window never reaches the cut (its fit ends where the
#: signal does, by the steadiness and SNR tests, well before).
CROP_AMPLITUDE_FLOOR = 1.0e-6
#: The decay length is taken from this fraction of the estimated α̂: on the thesis-scale LAMMPS subset the
#: fitted α̂ is 0.93–1.9 times the plane-wave estimate (scattering adds attenuation; the estimate is
#: high by ≤ 7 % at ω̂ = 1.4), so half of it leaves a factor 1.9 of margin at the worst point.
CROP_ALPHA_FRACTION = 0.5
#: Crop only where the kept channel is at most this fraction of the full one: a crop that saves less
#: (≤ 1.25× in grains, less still in steps) would make the run's grains differ from the packing's for
#: little gain.
CROP_MAX_KEPT = 0.8
#: ``waves.crop``: ``auto`` (crop where the plan says it saves) or ``none``.
CROPS = ("auto", "none")


@dataclass(frozen=True)
class CropPlan:
    """Where a run's channel is cut, and what that saves.

    Attributes
    ----------
    x_cut : float
        Grains with x ≥ x_cut are left out (d_small).
    x_right : float
        Inner face of the new right wall: smallest x of the grains in [x_cut − wall_thickness, x_cut).
    reach : float
        Distance from the driven face over which the estimated wave falls to ``CROP_AMPLITUDE_FLOOR``
        at ``CROP_ALPHA_FRACTION`` of the estimated α̂ (d_small).
    alpha_estimate : float
        The plane-wave estimate α̂ of the absorber design (per d_small).
    n_grains, n_kept : int
        Grains of the packing and of the cropped run (walls included).
    whole_n_steps : int
        Steps the same run would take in the whole channel (its plan without the crop).
    atom_step_saving : float
        (n_grains × whole_n_steps) / (n_kept × the cropped plan's steps): what the crop saves.
    """

    x_cut: float
    x_right: float
    reach: float
    alpha_estimate: float
    n_grains: int
    n_kept: int
    whole_n_steps: int = 0
    atom_step_saving: float = math.nan

    def as_dict(self) -> dict:
        return asdict(self)


def plan_crop(crop: str, *, alpha_estimate: float, absorber_length: float, x_left: float, x_right: float,
              d_max: float, wall_thickness: float, positions_x: np.ndarray, walls: np.ndarray) -> CropPlan | None:
    """The cut of one run (None: the run simulates the whole channel).

    The kept channel is x_left + max(reach, absorber_length) + absorber_length + 2 d_max + the new
    wall, with reach = ln(1/``CROP_AMPLITUDE_FLOOR``) / (``CROP_ALPHA_FRACTION`` · α̂_est): the window may
    run to the absorber's entrance as in the full channel, and the absorber keeps at most half the
    channel (as ``check_against_packing`` asks).  No crop unless ``crop`` is ``auto``, the run has an
    absorber and a positive α̂ estimate, and the kept channel is at most ``CROP_MAX_KEPT`` of the full one.

    Parameters
    ----------
    crop : str
        ``auto`` or ``none`` (``WavesRun.crop``; the caller passes ``none`` where a crop does not apply).
    alpha_estimate : float
        Plane-wave α̂ of the absorber design (per d_small).
    absorber_length : float
        The run's resolved absorber length (d_small).
    x_left, x_right : float
        Inner faces of the packing's walls (d_small).
    d_max, wall_thickness : float
        Largest diameter and the packing's wall thickness (d_small; wall_thickness > d_max, so no kept
        bulk grain touches a grain left out).
    positions_x, walls : arrays
        x of every grain and its wall flag (−1, 0, +1).

    Returns
    -------
    CropPlan or None
    """
    if crop != "auto" or not absorber_length > 0 or not (math.isfinite(alpha_estimate) and alpha_estimate > 0):
        return None
    if not wall_thickness > d_max:
        return None  # a kept bulk grain could touch a grain left out
    reach = math.log(1.0 / CROP_AMPLITUDE_FLOOR) / (CROP_ALPHA_FRACTION * alpha_estimate)
    kept = max(reach, absorber_length) + absorber_length + 2.0 * d_max
    if kept > CROP_MAX_KEPT * (x_right - x_left):
        return None
    x_cut = x_left + kept + wall_thickness
    x = np.asarray(positions_x, float)
    new_wall = (x < x_cut) & (x >= x_cut - wall_thickness) & (np.asarray(walls) == 0)
    if not new_wall.any():
        return None
    return CropPlan(x_cut=float(x_cut), x_right=float(x[new_wall].min()), reach=float(reach),
                    alpha_estimate=float(alpha_estimate), n_grains=int(len(x)), n_kept=int((x < x_cut).sum()))


def crop_packing(packing: PackingResult, x_cut: float) -> PackingResult:
    """The packing with the grains at x ≥ ``x_cut`` left out and the bulk grains of the last
    ``wall_thickness`` before it turned into right-wall grains (flag +1; ``types`` stay the species).

    The kept grains keep their order; ``grains["ids"]`` holds their LAMMPS ids (packing index + 1), the
    contacts are those between kept grains (renumbered), and the box's x length ends at ``x_cut``.

    Parameters
    ----------
    packing : PackingResult
        The whole packing (a channel).
    x_cut : float
        The cut (d_small), from :class:`CropPlan`.

    Returns
    -------
    PackingResult
        The cropped packing (in memory; ``path`` still names the whole packing's file).
    """
    g = packing.grains
    x = np.asarray(g["positions"], float)[:, 0]
    n = len(x)
    keep = x < x_cut
    wall_thickness = float(packing.parameters.get("wall_thickness", 3.0))
    walls = np.asarray(g["walls"]).copy()
    new_wall = keep & (x >= x_cut - wall_thickness) & (walls == 0)
    walls[new_wall] = 1
    index = np.flatnonzero(keep)
    grains = {key: np.asarray(value)[index] for key, value in g.items() if key != "ids"}
    grains["walls"] = walls[index]
    grains["ids"] = np.asarray(g.get("ids", np.arange(1, n + 1)))[index]
    c = packing.contacts
    pairs = np.asarray(c["pairs"], int)
    kept_contact = keep[pairs].all(axis=1) if len(pairs) else np.zeros(0, bool)
    renumber = np.full(n, -1)
    renumber[index] = np.arange(len(index))
    contacts = {key: np.asarray(value)[kept_contact] for key, value in c.items()}
    contacts["pairs"] = renumber[pairs[kept_contact]]
    lengths = np.asarray(packing.box_lengths, float).copy()
    lengths[0] = float(x_cut) - float(np.asarray(packing.box_lo, float)[0])
    return replace(packing, grains=grains, contacts=contacts, box_lengths=lengths)


def packing_for_run(packing: PackingResult, plan: dict) -> PackingResult:
    """The packing a run simulated: cropped where its plan (``params.json`` ``plan``) has a cut.

    Parameters
    ----------
    packing : PackingResult
        The whole packing.
    plan : dict
        The run's plan (:meth:`grainsound.waves.plan.WavesPlan.as_dict`; ``crop_x_cut`` when cropped).
    """
    x_cut = plan.get("crop_x_cut")
    if x_cut is None or not math.isfinite(float(x_cut)):
        return packing
    return crop_packing(packing, float(x_cut))
