"""Load, default and validate a sweep configuration, before any LAMMPS time is spent.

This module knows no system: what a system checks is its own module's business
(:mod:`grainsound.common.registry`).  Validation has four layers, in order:

1. every number, at any depth, must be finite (JSON Schema ranges let NaN through:
   ``nan >= 0`` and ``nan <= 1000`` are both false, so neither bound fails);
2. the JSON schema ``workflow/schemas/config.schema.yaml`` (types, ranges,
   allowed words, unknown keys), whose defaults are filled in first;
3. ``complete_config`` of the systems it consumes, then of the system itself: defaults
   that depend on other keys (on ``dimension``, for example), so that a consumer of packings
   gets the packing block completed as a packing sweep does;
4. the system's ``check_config``: physical checks the schema cannot express (an
   undamped chain driven above its cut-off, an amplitude that would open contacts,
   a packing channel too narrow for its walls).

Every error names the key, the offending value and the allowed range.
"""

from __future__ import annotations

import copy
import math
import re
from pathlib import Path
from typing import Any

import jsonschema
import yaml

from grainsound.common.specs import ConfigError
from grainsound.common.registry import get_system, systems_built

__all__ = ["ConfigError", "SCHEMA_PATH", "load_schema", "validate_config", "load_config", "check_finite"]

#: The schema of a source checkout.  Snakemake passes the workflow's own copy
#: (``workflow.basedir``), so a non-editable install never relies on this path.
SCHEMA_PATH = Path(__file__).resolve().parents[2] / "workflow" / "schemas" / "config.schema.yaml"


def load_schema(path: str | Path = SCHEMA_PATH) -> dict:
    """Read the JSON schema (YAML syntax); pass the workflow's own path outside a source checkout."""
    if not Path(path).is_file():
        raise ConfigError(f"no config schema at {path}: outside a source checkout, pass the workflow's "
                          "workflow/schemas/config.schema.yaml (the Snakefile does)")
    with open(path, encoding="utf-8") as handle:
        return yaml.safe_load(handle)


def check_finite(value: Any, path: tuple = ()) -> None:
    """Raise :class:`ConfigError` naming the key of the first non-finite number (NaN, ±inf), at any depth."""
    if isinstance(value, dict):
        for key, item in value.items():
            check_finite(item, path + (key,))
    elif isinstance(value, (list, tuple)):
        for index, item in enumerate(value):
            check_finite(item, path + (index,))
    elif isinstance(value, float) and not math.isfinite(value):
        raise ConfigError(f"{_key_path(path)} = {value!r} is invalid: every number in the config must be "
                          "finite (not NaN or ±inf). Allowed: see the key's range in "
                          "workflow/schemas/config.schema.yaml")


def _fill_defaults(schema: dict, instance: Any) -> Any:
    if not isinstance(instance, dict) or schema.get("type") != "object":
        return instance
    for key, sub in schema.get("properties", {}).items():
        if key not in instance and "default" in sub:
            instance[key] = copy.deepcopy(sub["default"])
        if key in instance:
            instance[key] = _fill_defaults(sub, instance[key])
    return instance


def _describe_range(schema: dict) -> str:
    parts = []
    if "enum" in schema:
        parts.append("one of " + ", ".join(map(repr, schema["enum"])))
    if "type" in schema:
        parts.append(f"type {schema['type']}")
    for word, sym in (("minimum", ">="), ("exclusiveMinimum", ">"), ("maximum", "<="),
                      ("exclusiveMaximum", "<")):
        if word in schema:
            parts.append(f"{sym} {schema[word]}")
    if "pattern" in schema:
        parts.append(f"matching {schema['pattern']}")
    if "properties" in schema and schema.get("additionalProperties") is False:
        parts.append("keys: " + ", ".join(schema["properties"]))
    return "; ".join(parts) or "see the schema"


def _key_path(path) -> str:
    out = ""
    for part in path:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out or "<top level>"


def validate_config(config: dict, schema: dict | None = None) -> dict:
    """Return a defaulted, validated copy of ``config`` or raise :class:`ConfigError`.

    Parameters
    ----------
    config : dict
        The merged Snakemake config (or any mapping read from YAML).
    schema : dict, optional
        Defaults to ``workflow/schemas/config.schema.yaml``.
    """
    schema = load_schema() if schema is None else schema
    if not isinstance(config, dict):
        raise ConfigError(f"the config must be a mapping of keys to values, got {type(config).__name__}")
    check_finite(config)
    config = _fill_defaults(schema, copy.deepcopy(config))
    validator = jsonschema.Draft202012Validator(schema)
    errors = sorted(validator.iter_errors(config), key=lambda e: list(map(str, e.absolute_path)))
    if errors:
        lines = []
        for err in errors:
            key = _key_path(err.absolute_path)
            if err.validator == "additionalProperties":
                known = ", ".join(err.schema.get("properties", {}))
                lines.append(f"{key}: unknown key(s) in {err.message.split('(')[-1].rstrip(')')}; "
                             f"allowed keys: {known}")
            else:
                lines.append(f"{key} = {err.instance!r} is invalid: {err.message}. "
                             f"Allowed: {_describe_range(err.schema)}")
        raise ConfigError("invalid config:\n  " + "\n  ".join(lines))
    if not re.fullmatch(r"[A-Za-z0-9][A-Za-z0-9_-]{0,63}", config["name"]):
        raise ConfigError(f"name = {config['name']!r} is invalid. Allowed: letters, digits, '_' and '-' "
                          "(it becomes a folder name)")
    for name in systems_built(config["system"]):
        complete = getattr(get_system(name), "complete_config", None)
        if complete is not None:
            config = complete(config)
    get_system(config["system"]).check_config(config)
    return config


def load_config(path: str | Path, base: str | Path | None = None, schema: dict | None = None) -> dict:
    """Read a YAML config file, merged over ``base`` as Snakemake merges ``--configfile``, and validate it.

    Parameters
    ----------
    path : path
        The sweep's YAML file.
    base : path, optional
        The workflow's default config (``config/config.yaml`` of the checkout next to the schema).
    schema : dict, optional
        Defaults to :func:`load_schema`.
    """
    base = Path(base) if base is not None else SCHEMA_PATH.parent.parent.parent / "config" / "config.yaml"
    with open(base, encoding="utf-8") as handle:
        merged = yaml.safe_load(handle) or {}
    with open(path, encoding="utf-8") as handle:
        override = yaml.safe_load(handle) or {}
    merged = _deep_merge(merged, override)
    return validate_config(merged, schema)


def _deep_merge(base: dict, override: dict) -> dict:
    out = copy.deepcopy(base)
    for key, value in override.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _deep_merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out
