"""The one deck-rendering path: fill a template's ``index`` variables with validated values.

Templates in ``lammps_inputs/`` are ordinary LAMMPS inputs whose parameters are
``variable NAME index DEFAULT`` lines at the top, so a template runs by hand
(``lmp -in chain.lmp -var omega 0.3``).  Rendering replaces each default with
the run's value and leaves every other line untouched; the rendered deck is a
concrete, self-contained input that ``lmp -in`` reruns as is.

No config text reaches a deck unchecked: a value is either a finite number,
written in Python's round-trip ``repr`` (digits, '.', 'e', sign only), or a
word from the variable's allow-list.  A template variable without a value, or
a value for a variable the template lacks, is an error.
"""

from __future__ import annotations

import math
import re

__all__ = ["DeckError", "WORD_VALUES", "template_variables", "render_deck"]

#: The only non-numeric values a deck accepts, per variable.
WORD_VALUES = {
    "drive_mode": frozenset({"continuous", "pulse"}),
    "initial": frozenset({"random", "data"}),  # packing.lmp: create the grains, or read initial.data
    "geometry": frozenset({"channel", "periodic"}),  # packing.lmp: the initial box, long in x or square
    "network": frozenset({"contacts", "bonds"}),  # waves.lmp: pair granular contacts, or the fixed bonded network
    "contact_model": frozenset({"granular", "gran/hooke"}),  # chain.lmp: the same law for equal masses
    "start": frozenset({"rest", "linear"}),  # waves.lmp: from rest, or on the linear steady state (start.dump)
}

_INDEX_LINE = re.compile(r"^(variable\s+)([A-Za-z_][A-Za-z0-9_]*)(\s+index\s+)(\S+)(.*)$")
_NUMBER = re.compile(r"^[+-]?(\d+(\.\d*)?|\.\d+)([eE][+-]?\d+)?$")


class DeckError(ValueError):
    """A value cannot be put into a deck safely, or the template does not match the values."""


def template_variables(text: str) -> dict[str, str]:
    """``{name: default}`` of the ``index`` variables declared in a template."""
    out = {}
    for line in text.splitlines():
        match = _INDEX_LINE.match(line)
        if match:
            out[match.group(2)] = match.group(4)
    return out


def format_value(name: str, value) -> str:
    """Deck text for one value, or :class:`DeckError` if it is not a safe number or allowed word."""
    if isinstance(value, bool):
        raise DeckError(f"{name} = {value!r}: booleans are not deck values")
    if isinstance(value, int):
        text = str(value)
    elif isinstance(value, float):
        if not math.isfinite(value):
            raise DeckError(f"{name} = {value!r}: must be a finite number")
        text = repr(value)
    elif isinstance(value, str):
        allowed = WORD_VALUES.get(name)
        if allowed is None or value not in allowed:
            raise DeckError(f"{name} = {value!r}: not an allowed word; allowed: "
                            f"{sorted(allowed) if allowed else 'a number'}")
        return value
    else:
        raise DeckError(f"{name} = {value!r}: type {type(value).__name__} is not a deck value")
    if not _NUMBER.match(text):  # defence in depth: never anything but a plain number
        raise DeckError(f"{name} = {value!r}: formats as {text!r}, not a plain number")
    return text


def render_deck(template_text: str, values: dict, source: str = "template") -> str:
    """Return the concrete deck for ``values``.

    Parameters
    ----------
    template_text : str
        A template from ``lammps_inputs/``.
    values : dict
        One value per ``index`` variable of the template.
    source : str
        Template name, recorded in the rendered deck's first line.
    """
    declared = template_variables(template_text)
    missing = sorted(set(declared) - set(values))
    extra = sorted(set(values) - set(declared))
    if missing or extra:
        raise DeckError(f"values do not match {source}: missing {missing}, not in template {extra}")
    formatted = {name: format_value(name, values[name]) for name in declared}
    lines = [f"# Rendered by grainsound from {source}; every parameter below is concrete."]
    for line in template_text.splitlines():
        match = _INDEX_LINE.match(line)
        if match:
            name = match.group(2)
            line = f"{match.group(1)}{name}{match.group(3)}{formatted[name]}{match.group(5)}"
        lines.append(line)
    return "\n".join(lines) + "\n"
