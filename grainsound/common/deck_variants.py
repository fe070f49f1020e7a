"""Engine settings of the LAMMPS decks, and the deck variants that measure them (docs/performance.md, 'Engine').

The production decks are rendered by :mod:`grainsound.common.decks` only.  This module holds what the
engine benchmark (``scripts/benchmarks/engine.py``) and its tests need to compare a rendered deck
with the same system under other settings:

* :func:`strip_output` / :func:`no_output_deck`: the rendered deck with output items removed
  (the signal dump, the drive log, the health section, the every-step opening count, thermo);
  the physics (pair style, drive, integration, timestep, steps) is untouched;
* :func:`strip_waves_output` / :func:`waves_no_output_deck`: the same for a rendered waves deck
  (``lammps_inputs/waves.lmp``: the signal dump, the contact-change check, the wall force, thermo,
  the initial and final files);
* :func:`set_neighbor`: other ``neighbor`` / ``neigh_modify`` settings;
* :func:`gran_hooke_gamma`: the dashpot of the same contact law written with ``pair gran/hooke``
  (chain.lmp's ``contact_model``).

``pair granular`` with ``hooke κ γ ... damping velocity`` gives the normal force
F = κδ − γ v_n.  ``pair gran/hooke`` (``Kn gamma_n`` with ``Kt = 0``, ``xmu = 0``) gives
F = κδ − m_eff γ_n v_n with m_eff = m_i m_j/(m_i + m_j), the reduced mass; for grains of one mass m
that is F = κδ − (m/2) γ_n v_n, so γ_n = 2γ/m.  A contact with a grain that is not time-integrated
(fix move, setforce) still uses both masses, so the driven and the anchored grains of the chain are
no exception as long as every mass is m.  With unequal masses the two laws differ: gran/hooke is
offered for the chain (one mass) only.
"""

from __future__ import annotations

__all__ = ["OUTPUT_ITEMS", "WAVES_OUTPUT_ITEMS", "commands", "strip_output", "no_output_deck", "strip_waves_output",
           "waves_no_output_deck", "set_neighbor", "gran_hooke_gamma"]

#: The output items of chain.lmp that :func:`strip_output` can remove.
OUTPUT_ITEMS = ("signal dump", "drive log", "health", "openings", "thermo", "final files")


def commands(text: str) -> list[str]:
    """The deck's logical lines: physical lines joined across ``&`` continuations (newlines kept)."""
    out, current, quoted = [], [], False
    for line in text.splitlines(keepends=True):
        current.append(line)
        quoted ^= line.count('"""') % 2 == 1  # a triple-quoted text spans lines without '&'
        if not quoted and not line.rstrip().endswith("&"):
            out.append("".join(current))
            current = []
    if current:
        out.append("".join(current))
    return out


def _strip_health(text: str) -> str:
    a = text.index("# ---------------------------- numerical health")
    b = text.index("# ---------------------------- run ")
    return text[:a] + text[b:]


def strip_output(text: str, items) -> str:
    """``text`` (a rendered chain deck) without the given :data:`OUTPUT_ITEMS`.

    ``"openings"`` does not remove the count but evaluates it at the health samples only (what an
    every-step count costs); ``"health"`` removes the whole health section and what reads it.
    """
    items = set(items)
    unknown = items - set(OUTPUT_ITEMS)
    if unknown:
        raise ValueError(f"unknown output items {sorted(unknown)}; allowed {OUTPUT_ITEMS}")
    if "health" in items:
        text = _strip_health(text)
    kept = []
    for cmd in commands(text):
        head = cmd.split()[:2] if cmd.strip() else []
        word = head[0] if head else ""
        name = head[1] if len(head) > 1 else ""
        if "signal dump" in items and word in ("dump", "dump_modify") and name == "signal":
            continue
        if "drive log" in items and word == "fix" and name == "drive_log":
            continue
        if "openings" in items and word == "fix" and name == "openings":
            cmd = cmd.replace("ave/time 1 1 1", "ave/time ${health_every} 1 ${health_every}")
        if "openings" in items and word == "variable" and name == "opened":
            cmd = cmd.replace("(step+1)", "(floor(step/${health_every})+1)*${health_every}")
        if "thermo" in items and word == "thermo":
            cmd = "thermo          0\n"
        if ("health" in items or "openings" in items) and "thermo_style" in cmd:
            cmd = cmd.replace(" v_opened", "")
        if ("health" in items or "final files" in items) and word == "print" and '"""step' in cmd:
            continue
        if "final files" in items and (word == "write_dump" or (word == "print" and "file energy.txt" in cmd)):
            continue
        kept.append(cmd)
    return "".join(kept)


def no_output_deck(text: str) -> str:
    """The same system with no output at all: every :data:`OUTPUT_ITEMS` removed, one thermo line."""
    return strip_output(text, [i for i in OUTPUT_ITEMS if i != "openings"])


#: The output and health items of waves.lmp that :func:`strip_waves_output` can remove.
WAVES_OUTPUT_ITEMS = ("signal dump", "contact check", "wall force", "thermo", "final files")


def _cut_section(text: str, start: str, end: str) -> str:
    a = text.index(f"# ---------------------------- {start}")
    b = text.index(f"# ---------------------------- {end}")
    return text[:a] + text[b:]


def strip_waves_output(text: str, items) -> str:
    """``text`` (a rendered waves deck) without the given :data:`WAVES_OUTPUT_ITEMS`.

    ``"contact check"`` removes the contact-change section (``compute contact/atom`` and the running
    maximum kept by ``fix store/state``) and what reads it (thermo's count, the final dump's columns,
    ``contacts.txt``); ``"wall force"`` the energy-balance section (the wall-force reduction and its
    file); ``"final files"`` the initial and final dumps and ``contacts.txt``.  The physics (pair style,
    drive, absorber, integration, timestep, steps) is untouched.
    """
    items = set(items)
    unknown = items - set(WAVES_OUTPUT_ITEMS)
    if unknown:
        raise ValueError(f"unknown output items {sorted(unknown)}; allowed {WAVES_OUTPUT_ITEMS}")
    if "contact check" in items:
        text = _cut_section(text, "contact changes", "energy balance")
    if "wall force" in items:
        text = _cut_section(text, "energy balance", "run ")
    kept = []
    for cmd in commands(text):
        words = cmd.split()
        word, name = (words + ["", ""])[:2]
        if "signal dump" in items and word in ("dump", "dump_modify") and name == "signal":
            continue
        if "thermo" in items and word == "thermo":
            cmd = "thermo          0\n"
        if "contact check" in items and word == "thermo_style":
            cmd = cmd.replace(" c_nchanged", "")
        if ("contact check" in items or "final files" in items) and (
                word == "write_dump" and "final.dump" in cmd or word == "print" and "file contacts.txt" in cmd):
            continue
        if "final files" in items and word == "write_dump":
            continue
        kept.append(cmd)
    return "".join(kept)


def waves_no_output_deck(text: str) -> str:
    """The same waves system with no output and no health at all: every :data:`WAVES_OUTPUT_ITEMS` removed."""
    return strip_waves_output(text, WAVES_OUTPUT_ITEMS)


def set_neighbor(text: str, skin: float | None = None, style: str | None = None, every: int | None = None,
                 delay: int | None = None, check: str | None = None) -> str:
    """``text`` with its ``neighbor`` / ``neigh_modify`` settings replaced where given."""
    out = []
    for cmd in commands(text):
        words = cmd.split()
        if words[:1] == ["neighbor"]:
            words[1] = repr(float(skin)) if skin is not None else words[1]
            words[2] = style or words[2]
            cmd = " ".join(words) + "\n"
        elif words[:1] == ["neigh_modify"]:
            opts = dict(zip(words[1::2], words[2::2]))
            for key, value in (("delay", delay), ("every", every), ("check", check)):
                if value is not None:
                    opts[key] = str(value)
            cmd = "neigh_modify " + " ".join(f"{k} {v}" for k, v in opts.items()) + "\n"
        out.append(cmd)
    return "".join(out)


def gran_hooke_gamma(gamma: float, mass: float) -> float:
    """``pair gran/hooke``'s γ_n for the dashpot γ of ``pair granular`` between two grains of mass m.

    gran/hooke scales its damping by the reduced mass m_eff = m/2: γ v_n = m_eff γ_n v_n, so
    γ_n = 2γ/m (units of 1/time; reduced units: γ̂_n = 2γ̂ for m = 1).
    """
    return 2.0 * float(gamma) / float(mass)
