"""Bad input fails before LAMMPS with the key, the value and the allowed range; no deck injection."""

import copy
import re
from pathlib import Path

import pytest

from grainsound.chain.plan import deck_variables
from grainsound.chain.plan import expand as expand_runs
from grainsound.common.config import ConfigError, validate_config
from grainsound.common.decks import DeckError, format_value, render_deck, template_variables
from grainsound.common.registry import get_system
from tests.conftest import TEMPLATE, TEMPLATES, make_run

GOOD = {"name": "t", "system": "chain", "n_grains": 400,
        "sweep": {"omega_hat": [0.5], "gamma_hat": [0.1]}}


def with_change(path: str, value):
    cfg = copy.deepcopy(GOOD)
    node = cfg
    keys = path.split(".")
    for key in keys[:-1]:
        node = node.setdefault(key, {})
    node[keys[-1]] = value
    return cfg


def test_defaults_are_filled_and_valid():
    cfg = validate_config(GOOD)
    assert cfg["drive"]["mode"] == "continuous" and cfg["overlap"] == 0.1
    assert [r.run_id for r in expand_runs(cfg)] == ["continuous_w0.5_g0.1"]


BAD_INPUTS = [
    # (key, value, text the message must contain)
    ("name", "../escape", "name"),
    ("system", "granite", "system"),
    ("n_grains", 5, "n_grains"),
    ("n_grains", 12.5, "n_grains"),
    ("overlap", 0.0, "overlap"),
    ("drive.mode", "square", "drive.mode"),
    ("drive.amplitude", -1e-4, "drive.amplitude"),
    ("drive.lockin_periods", 1, "drive.lockin_periods"),
    ("sweep.gamma_hat", [-0.1], "sweep.gamma_hat[0]"),      # negative dashpot
    ("sweep.omega_hat", [0.0], "sweep.omega_hat[0]"),
    ("sweep.omega_hat", ["fast"], "sweep.omega_hat[0]"),
    ("sweep.omega_hat", [], "sweep.omega_hat"),
    ("timestep.tolerance", 0.5, "timestep.tolerance"),
    ("resources.mpi_ranks", 0, "resources.mpi_ranks"),
    ("colour", "red", "unknown key"),                       # unknown top-level key
    ("drive.shape", "sine", "unknown key"),                 # unknown nested key
]


@pytest.mark.parametrize("key,value,needle", BAD_INPUTS)
def test_bad_input_is_refused_with_key_and_range(key, value, needle):
    with pytest.raises(ConfigError) as info:
        validate_config(with_change(key, value))
    message = str(info.value)
    assert needle in message
    assert "Allowed" in message or "allowed" in message


def test_amplitude_that_opens_contacts_is_refused():
    cfg = with_change("drive.amplitude", 0.009)
    cfg["sweep"]["omega_hat"] = [1.5]
    with pytest.raises(ConfigError, match=r"drive.amplitude = 0.009 .*Allowed: amplitude < "):
        validate_config(cfg)


def test_sweep_name_with_a_newline_is_refused():
    with pytest.raises(ConfigError, match="name"):
        validate_config(with_change("name", "demo\n"))


def test_undamped_chain_above_cutoff_is_refused():
    cfg = with_change("sweep", {"omega_hat": [2.5], "gamma_hat": [0.0]})
    with pytest.raises(ConfigError, match=r"sweep.omega_hat = 2.5.*cut-off.*Allowed: 0 < omega_hat < 2"):
        validate_config(cfg)


def test_chain_too_short_for_the_drive_is_refused():
    cfg = with_change("n_grains", 30)
    with pytest.raises(ConfigError, match=r"n_grains = 30 is too small.*Allowed: n_grains >= \d+"):
        validate_config(cfg)
    pulse = with_change("drive", {"mode": "pulse"})
    with pytest.raises(ConfigError, match="too small for a pulse"):
        validate_config(pulse)


def test_keys_of_other_systems_are_accepted_and_ignored():
    cfg = validate_config(with_change("dimension", 3))
    assert [r.run_id for r in expand_runs(cfg)] == ["continuous_w0.5_g0.1"]


def test_template_variables_match_the_planner():
    text = TEMPLATE.read_text()
    assert set(template_variables(text)) == set(deck_variables(make_run(0.5, 0.1)))


def test_rendered_deck_holds_every_value_and_nothing_else_changes():
    text = TEMPLATE.read_text()
    values = deck_variables(make_run(0.5, 0.1))
    deck = render_deck(text, values, "chain.lmp")
    for name, value in values.items():
        assert re.search(rf"^variable\s+{name}\s+index\s+{re.escape(format_value(name, value))}(\s|$)", deck,
                         re.M)
    body = [ln for ln in deck.splitlines()[1:] if not ln.startswith("variable ")]
    assert body == [ln for ln in text.splitlines() if not ln.startswith("variable ")]


INJECTIONS = ["1\nshell touch X", "${x}", "$(1+1)", "include f", "0.1 # x", "v_x", "1;quit", " 1", "continuous\n"]


@pytest.mark.parametrize("payload", INJECTIONS)
def test_injection_is_refused_in_every_deck_field(payload):
    text = TEMPLATE.read_text()
    values = deck_variables(make_run(0.5, 0.1))
    for name in values:
        bad = dict(values, **{name: payload})
        with pytest.raises(DeckError, match=name):
            render_deck(text, bad, "chain.lmp")


@pytest.mark.parametrize("payload", INJECTIONS)
def test_injection_is_refused_by_the_config_schema(payload):
    for key in ("system", "drive.mode", "n_grains", "drive.amplitude", "sweep.omega_hat"):
        value = [payload] if key.startswith("sweep") else payload
        with pytest.raises(ConfigError):
            validate_config(with_change(key, value))


def test_non_finite_and_bool_values_are_refused():
    for bad in (float("nan"), float("inf"), True, None, [1.0]):
        with pytest.raises(DeckError):
            format_value("omega", bad)
    assert format_value("omega", 1e-4) == "0.0001"
    assert Path(TEMPLATE).exists()


PACKING_BASE = {"name": "p", "system": "packing", "dimension": 2, "n_grains": 300}
PACKING_DECK_KEYS = ["dimension", "n_grains", "sweep.pressure", "sweep.seed", "packing.diameter_ratio",
                     "packing.fraction_large", "packing.polydispersity", "packing.size_bins",
                     "packing.width_factor", "packing.wall_thickness", "packing.phi_init",
                     "packing.pressure_tolerance", "packing.max_cycles", "packing.check_time", "packing.geometry"]


def _assert_every_key_refuses(base: dict, keys: list[str], payload) -> None:
    """``payload`` put into each dotted key of ``base`` (as a one-item list under ``sweep``) is refused."""
    for key in keys:
        config = copy.deepcopy(base)
        head, _, tail = key.partition(".")
        value = [payload] if head == "sweep" else payload
        if tail:
            config.setdefault(head, {})[tail] = value
        else:
            config[head] = value
        with pytest.raises(ConfigError):
            validate_config(config)


@pytest.mark.parametrize("payload", INJECTIONS)
def test_injection_is_refused_in_every_packing_field(payload):
    """Every packing key (each reaches the decks or the initial data file) refuses the payload,
    and the packing templates refuse it in every index variable."""

    _assert_every_key_refuses(PACKING_BASE, PACKING_DECK_KEYS, payload)
    packing_values = {"dimension": 2, "seed": 1, "initial": "data", "geometry": "channel", "n_grains": 300,
                      "diameter_ratio": 1.4,
                      "fraction_large": 0.5, "width_factor": 10.0, "phi_init": 0.87, "kappa": 1.0,
                      "pressure": 1e-2, "tolerance": 0.01, "max_cycles": 120, "bulk_guess": 0.3, "shear": 0.1,
                      "max_step": 0.05, "compress_steps": 200, "damping": 1.0, "md_dt": 0.05, "ftol": 1e-5,
                      "max_iterations": 400000, "fire_dt": 0.05}
    for template, values in (("packing.lmp", packing_values),
                             ("packing_check.lmp", {"kappa": 1.0, "dt": 0.05})):
        text = (TEMPLATES / template).read_text()
        render_deck(text, values, template)  # the clean values render
        for name in values:
            with pytest.raises(DeckError, match=name):
                render_deck(text, dict(values, **{name: payload}), template)


# ---- non-finite numbers: JSON Schema ranges let NaN through, so they are refused first

NON_FINITE_CASES = [
    ({"sweep": {"gamma_hat": [float("nan")]}}, r"sweep\.gamma_hat\[0\] = nan"),
    ({"sweep": {"omega_hat": [0.5, float("inf")]}}, r"sweep\.omega_hat\[1\] = inf"),
    ({"overlap": float("nan")}, r"overlap = nan"),
    ({"drive": {"amplitude": float("-inf")}}, r"drive\.amplitude = -inf"),
    ({"timestep": {"tolerance": float("nan")}}, r"timestep\.tolerance = nan"),
    ({"system": "packing", "packing": {"phi_init": float("nan")}}, r"packing\.phi_init = nan"),
    ({"system": "packing", "sweep": {"pressure": [float("nan")]}}, r"sweep\.pressure\[0\] = nan"),
    ({"system": "fit", "fit": {"c0_m_s": float("inf")}}, r"fit\.c0_m_s = inf"),
    ({"system": "waves", "waves": {"absorber_length": float("nan")}}, r"waves\.absorber_length = nan"),
    ({"system": "waves", "sweep": {"pressure": [0.01], "omega_hat": [float("inf")]}}, r"sweep\.omega_hat\[0\] = inf"),
]


@pytest.mark.parametrize("override,message", NON_FINITE_CASES)
def test_non_finite_numbers_are_refused_naming_the_key_before_planning(override, message, monkeypatch):
    import grainsound.chain
    import grainsound.fit
    import grainsound.packing
    import grainsound.waves

    def planning_must_not_run(*args, **kwargs):
        raise AssertionError("planning code ran on a config with a non-finite number")

    for module in (grainsound.chain, grainsound.packing, grainsound.fit, grainsound.waves):
        monkeypatch.setattr(module, "check_config", planning_must_not_run)
    config = {"name": "t", **override}
    with pytest.raises(ConfigError, match=message + r".*finite"):
        validate_config(config)


def test_nan_from_yaml_is_refused_with_the_key():
    """`.nan` in YAML (what a user types) becomes a float NaN and is refused like any other."""
    import yaml

    config = yaml.safe_load("name: t\nsweep:\n  gamma_hat: [.nan]\n")
    with pytest.raises(ConfigError, match=r"sweep\.gamma_hat\[0\] = nan"):
        validate_config(config)


REPEATED_SWEEP_VALUES = [
    # (config, the message naming the sweep values that repeat and the run they define)
    ({**GOOD, "sweep": {"omega_hat": [0.5, 0.5], "gamma_hat": [0.1]}},
     "sweep: ω̂=0.5, γ̂=0.1 appears twice (run continuous_w0.5_g0.1)"),
    ({"name": "p", "system": "packing", "dimension": 2, "n_grains": 300,
      "sweep": {"pressure": [0.001], "seed": [1, 1]}},
     "sweep: pressure=0.001, seed=1 appears twice (packing d2_p0.001_s1)"),
    ({"name": "w", "system": "waves", "n_grains": 200,
      "sweep": {"pressure": [0.01], "seed": [1], "omega_hat": [0.5], "gamma_hat": [1.0, 1]}},
     "sweep: ω̂=0.5, γ̂=1 for packing d2_p0.01_s1 appears twice (run d2_p0.01_s1_w0.5_g1)"),
]


@pytest.mark.parametrize("config,message", REPEATED_SWEEP_VALUES)
def test_a_repeated_sweep_value_is_refused_naming_it(config, message):
    """Every system's expand refuses two sweep points that are the same run, naming the values."""
    with pytest.raises(ConfigError) as info:
        get_system(config["system"]).expand(validate_config(config))
    assert str(info.value) == message


# ---- defaults that depend on the dimension

def test_packing_defaults_follow_the_dimension():
    """The 2D default channel factor W = 10 would give 1000 spheres a 10 d channel (refused: shorter
    than four walls); a 3D config gets W = 4 and validates, an explicit W is kept."""
    from grainsound.packing.plan import expand as expand_packings

    three = validate_config({"name": "t", "system": "packing", "dimension": 3, "n_grains": 1000})
    assert three["packing"]["width_factor"] == 4.0
    (run,) = expand_packings(three)
    assert run.width_factor == 4.0
    two = validate_config({"name": "t", "system": "packing", "dimension": 2, "n_grains": 1000})
    assert two["packing"]["width_factor"] == 10.0
    explicit = validate_config({"name": "t", "system": "packing", "dimension": 3, "n_grains": 1000,
                                "packing": {"width_factor": 3.5}})
    assert explicit["packing"]["width_factor"] == 3.5
    with pytest.raises(ConfigError, match="packing.width_factor = 10.0|shorter than 4 wall"):
        validate_config({"name": "t", "system": "packing", "dimension": 3, "n_grains": 1000,
                         "packing": {"width_factor": 10.0}})


WAVES_BASE = {"name": "w", "system": "waves", "n_grains": 200, "sweep": {"pressure": [0.01], "seed": [1]}}
WAVES_KEYS = ["engine", "waves.absorber_length", "waves.absorber_strength", "waves.absorber_slabs",
              "waves.slab_width", "sweep.omega_hat", "sweep.gamma_hat", "drive.amplitude"]


def _deck_defaults(text: str) -> dict:
    """A template's own defaults as typed values (numbers, or the allow-listed words)."""
    out = {}
    for name, default in template_variables(text).items():
        try:
            out[name] = int(default)
        except ValueError:
            try:
                out[name] = float(default)
            except ValueError:
                out[name] = default
    return out


@pytest.mark.parametrize("payload", INJECTIONS)
def test_injection_is_refused_in_every_waves_field(payload):
    """Every waves key refuses the payload, and waves.lmp refuses it in every index variable."""
    _assert_every_key_refuses(WAVES_BASE, WAVES_KEYS, payload)
    text = (TEMPLATES / "waves.lmp").read_text()
    values = _deck_defaults(text)
    render_deck(text, values, "waves.lmp")  # its own defaults render
    for name in values:
        with pytest.raises(DeckError, match=name):
            render_deck(text, dict(values, **{name: payload}), "waves.lmp")
