"""The config's plain parts, which every module may import: its error, paths, keys and hash.

:class:`ConfigError` (one line naming the offending key), the repository's paths, reading and
merging the YAML files, the frame period, dotted overrides, the checks the study sections share,
and the config's hash. :mod:`aptrack.config` builds loading and validation on them, and calls the
studies' own checks; the studies import this module, never :mod:`aptrack.config`, so that no
import circle runs through the config.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from collections.abc import Collection, Mapping
from pathlib import Path
from typing import Any

import yaml

REPO = Path(__file__).resolve().parents[2]
DEFAULT_CONFIG = REPO / "config" / "config.yaml"


class ConfigError(ValueError):
    """A configuration problem; ``str(err)`` is the one line shown to the user."""

    def __init__(self, key: str, problem: str):
        self.key, self.problem = key, problem
        super().__init__(f"config error: {key}: {problem}")


def dotted_key(path: Any) -> str:
    """A key path as the error messages name it: ``loop.platform``, ``segments[0]``."""
    out = ""
    for part in path:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out or "<root>"


def frame_period(cfg: Mapping[str, Any]) -> float:
    """The frame period h, s (``frames.period_s``): every stage's sampling period.

    Parameters
    ----------
    cfg
        A validated config.

    Returns
    -------
    float
        The camera's frame period, at which every trajectory is sampled and every tracker steps.
    """
    return float(cfg["frames"]["period_s"])


def experiment_duration(cfg: Mapping[str, Any]) -> float:
    """The length of the trajectory Tab. 1 and its studies run on, s (frames times h).

    That trajectory is the paper's wall path (``scenario``), sampled at t = 0, h, ...: its
    ``round(scenario.duration_s / h)`` frames cover that many periods, as
    :attr:`aptrack.trajectory.Trajectory.duration` counts them. The checks of what runs on
    Tab. 1's runs (a blackout, the hand-over study's window) read this, not the wall's key.
    """
    h = frame_period(cfg)
    return round(float(cfg["scenario"]["duration_s"]) / h) * h


def check_bounds(cfg: Mapping[str, Any], where: str, params: Mapping[str, Any]) -> None:
    """The (a, b) bounds of a tracker's parameters: ordered, and a stable transition at h."""
    h = frame_period(cfg)
    for key in ("a_bounds", "b_bounds"):
        bounds = params.get(key)
        if bounds is not None and not bounds[0] <= bounds[1]:
            raise ConfigError(f"{where}.{key}", f"lower bound {bounds[0]} above upper {bounds[1]}")
    bounds = params.get("a_bounds", cfg["trackers"]["a_bounds"])
    # null: no bounds (eq. 10 literally); what a diverging model then does is measured.
    upper = -math.inf if bounds is None else bounds[1]
    if upper * h > 1.0:
        raise ConfigError(
            f"{where}.a_bounds",
            f"upper bound {upper} 1/s times h = {h} s exceeds 1: the model would grow "
            "by more than e per step and overflow",
        )


def check_declared(where: str, spec: Mapping[str, Any], declared: Collection[str]) -> None:
    """A variant sets only options its tracker declares (``declared``: the shared and its own).

    The caller names them (``trackers.entry(spec["method"]).all_options()``), so that this
    module imports no tracker.
    """
    for key in spec:
        if key != "method" and key not in declared:
            raise ConfigError(
                f"{where}.{key}",
                f"not an option of tracker {spec['method']!r} (its options: "
                f"{', '.join(sorted(declared))})",
            )


def apply_overrides(cfg: Mapping[str, Any], overrides: Mapping[str, Any]) -> dict:
    """A deep copy of ``cfg`` with dotted keys (``trackers.forgetting``) set to new values.

    Raises
    ------
    KeyError
        If a dotted key does not name an existing key of the config.
    """
    out = json.loads(json.dumps(cfg))
    for dotted, value in overrides.items():
        node = out
        *parents, last = dotted.split(".")
        for part in parents:
            node = node[part]
        if last not in node and not (parents[:1] == ["variants"] and len(parents) == 2):
            raise KeyError(dotted)
        node[last] = value
    return out


def parse_yaml(text: str) -> Any:
    """YAML ``text``, parsed by libyaml where PyYAML has it.

    Every job parses the config, and the pure-Python parser costs tens of ms a time; a syntax
    error is re-parsed by the pure-Python parser, whose messages say what it expected.
    """
    loader = getattr(yaml, "CSafeLoader", None)
    if loader is not None:
        try:
            return yaml.load(text, Loader=loader)
        except yaml.YAMLError:
            pass
    return yaml.safe_load(text)


def read_file(path: str | Path) -> dict:
    """Parse one config file (not yet validated)."""
    path = Path(path)
    name = str(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise ConfigError(name, f"cannot read the file ({exc.strerror})") from None
    try:
        cfg = parse_yaml(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or "invalid YAML"
        raise ConfigError(name, f"YAML syntax error{where}: {problem}") from None
    if cfg is None:
        raise ConfigError(name, "the file is empty")
    return cfg


def merge(base: Mapping[str, Any], over: Mapping[str, Any]) -> dict:
    """``over`` merged into a copy of ``base`` as Snakemake merges config files.

    Mappings are merged key by key, recursively; any other value (a list included) replaces.
    """
    out = json.loads(json.dumps(base))
    for key, value in over.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), Mapping):
            out[key] = merge(out[key], value)
        else:
            out[key] = json.loads(json.dumps(value))
    return out


def split_paths(spec: str | Path) -> list[Path]:
    """The files of a config spec: one path, or several joined by ``os.pathsep``."""
    return [Path(p) for p in str(spec).split(os.pathsep) if p]


def describe_paths(spec: str | Path) -> str:
    """The files of a config spec for a reader: relative to the repository where inside it."""
    names = []
    for p in split_paths(spec):
        try:
            names.append(str(p.resolve().relative_to(REPO)))
        except ValueError:
            names.append(p.name)
    return " merged with ".join(names)


def config_hash(cfg: Mapping[str, Any]) -> str:
    """SHA-256 of the resolved config in canonical JSON (sorted keys), for provenance."""
    canon = json.dumps(cfg, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(canon.encode()).hexdigest()
