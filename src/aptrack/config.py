"""The configuration: loading, validation, and the table of open choices.

Every choice the paper leaves open lives in ``config/config.yaml`` with its reason as the comment
on its line; ``config/schema.yaml`` (JSON Schema) states what values are allowed. Validation here
runs before anything is computed or written, and turns every problem into one line
``config error: <key>: <problem>``, raised as :class:`ConfigError`. Two checks JSON Schema cannot
make are done by hand: non-finite numbers (YAML reads ``.nan`` and ``.inf`` as floats, and every
bound compares false with NaN, so a schema lets NaN through) and the consistency between keys
(segment durations adding up to the total, the total being a whole number of frames).

The frame period h, which clocks every stage (the trajectory's samples, the measurements, the
trackers' steps, the closed loop's camera), is ``frames.period_s`` (:func:`frame_period`); the
``scenario`` section is the paper's wall path alone. A key that moved (:data:`MOVED`) is refused
with one line naming its new place.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import re
from collections.abc import Mapping
from functools import cache
from pathlib import Path
from typing import Any

import jsonschema
import jsonschema.exceptions
import yaml

from .configbase import (
    DEFAULT_CONFIG,
    REPO,
    ConfigError,
    apply_overrides,
    check_bounds,
    check_declared,
    config_hash,
    describe_paths,  # noqa: F401 (re-exported: config.describe_paths is the report's)
    dotted_key,
    experiment_duration,
    frame_period,
    merge,
    parse_yaml,
    read_file,
    split_paths,
)

SCHEMA = REPO / "config" / "schema.yaml"
#: The trackers' part of the schema, generated from the registry (``python -m aptrack schema``).
TRACKERS_SCHEMA = REPO / "config" / "trackers.schema.yaml"


#: Keys that moved: an old config still setting one is told where it went (key: new key, why).
MOVED = {
    "scenario.h": (
        "frames.period_s",
        "the frame period clocks every stage and trajectory, not only the wall's",
    ),
}


def _check_finite(node: Any, path: tuple = ()) -> None:
    if isinstance(node, float) and not math.isfinite(node):
        raise ConfigError(dotted_key(path), f"non-finite number {node!r} is not allowed")
    if isinstance(node, Mapping):
        for k, v in node.items():
            _check_finite(v, (*path, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            _check_finite(v, (*path, i))


def moved_key(key: str) -> ConfigError | None:
    """The error for a dotted key that moved (:data:`MOVED`), or None for any other key."""
    if key not in MOVED:
        return None
    new, why = MOVED[key]
    return ConfigError(key, f"moved to {new} ({why}): set {new} instead")


def _check_moved(cfg: Mapping[str, Any]) -> None:
    for key in MOVED:
        node: Any = cfg
        for part in key.split("."):
            node = node.get(part) if isinstance(node, Mapping) else None
        if node is not None:
            raise moved_key(key)


@cache
def schema() -> dict:
    """The JSON Schema of the config, read from ``config/schema.yaml``."""
    return parse_yaml(SCHEMA.read_text())


@cache
def _validator() -> jsonschema.Draft202012Validator:
    """The schema's validator, its references into the trackers' file resolved."""
    from referencing import Registry, Resource

    trackers_part = Resource.from_contents(parse_yaml(TRACKERS_SCHEMA.read_text()))
    registry = Registry().with_resource(TRACKERS_SCHEMA.resolve().as_uri(), trackers_part)
    root = {**schema(), "$id": SCHEMA.resolve().as_uri()}
    return jsonschema.Draft202012Validator(root, registry=registry)


def trackers_schema_text() -> str:
    """The text of ``config/trackers.schema.yaml`` as the tracker registry declares it."""
    from . import trackers

    header = (
        "# Generated from the tracker registry (aptrack.trackers) by `python -m aptrack schema`;\n"
        "# do not edit: declare a tracker's options in its module (a test checks this file).\n"
    )
    return header + yaml.safe_dump(
        trackers.schema_fragment(), sort_keys=False, width=100, default_flow_style=None
    )


def _schema_error(err: jsonschema.exceptions.ValidationError) -> ConfigError:
    path = list(err.absolute_path)
    if err.validator in ("additionalProperties", "unevaluatedProperties"):
        names = re.findall(r"'([^']*)'", err.message)
        extra = [n for n in names if n in err.instance] or ["?"]
        return ConfigError(dotted_key([*path, extra[0]]), "unknown key")
    if err.validator == "required":
        missing = re.match(r"'([^']*)'", err.message)
        name = missing.group(1) if missing else "?"
        return ConfigError(dotted_key([*path, name]), "required key is missing")
    if err.validator == "not" and path:
        return ConfigError(dotted_key(path), f"{err.instance!r} is not allowed here")
    message = err.message.replace("\n", " ")
    if len(message) > 200:
        message = message[:200] + "..."
    return ConfigError(dotted_key(path), message)


def validate(cfg: Any) -> dict:
    """Validate a resolved config (a mapping); return it or raise :class:`ConfigError`.

    Parameters
    ----------
    cfg
        The parsed config.

    Returns
    -------
    dict
        ``cfg`` itself, checked.

    Raises
    ------
    ConfigError
        On the first problem found, naming the offending key.
    """
    if not isinstance(cfg, Mapping):
        raise ConfigError("<root>", f"expected a mapping of keys, got {type(cfg).__name__}")
    _check_moved(cfg)
    _check_finite(cfg)
    validator = _validator()
    plain = {k: v for k, v in cfg.items() if k != "_sweep_point"}
    err = jsonschema.exceptions.best_match(validator.iter_errors(plain))
    if err is not None:
        raise _schema_error(err)
    _check_consistency(cfg)
    return dict(cfg)


def _check_consistency(cfg: Mapping[str, Any]) -> None:
    scn = cfg["scenario"]
    total = sum(float(s["duration_s"]) for s in scn["segments"])
    if not math.isclose(total, scn["duration_s"], rel_tol=1e-9):
        raise ConfigError(
            "scenario.segments",
            f"segment durations add up to {total:g} s, not scenario.duration_s = "
            f"{scn['duration_s']:g} s",
        )
    # The wall path is sampled at the frames: its duration must hold a whole number of them.
    steps = scn["duration_s"] / frame_period(cfg)
    if not math.isclose(steps, round(steps), rel_tol=1e-9) or round(steps) < 10:
        raise ConfigError(
            "frames.period_s",
            f"scenario.duration_s / period_s = {steps:g} must be a whole number of frames, "
            "at least 10",
        )
    for where, params in [("trackers", cfg["trackers"])] + [
        (f"variants.{name}", v) for name, v in cfg["variants"].items()
    ]:
        check_bounds(cfg, where, params)
    from . import trackers

    for name, spec in cfg["variants"].items():
        declared = trackers.entry(spec["method"]).all_options()
        check_declared(f"variants.{name}", spec, declared)
    _check_tuning(cfg)
    for name in ("rls_pf", "kalman"):
        if name not in cfg["variants"]:
            raise ConfigError("variants", f"Tab. 1 needs a variant named {name!r}")
    for i, name in enumerate(cfg["loop"]["variants"]):
        if name != "oracle" and name not in cfg["variants"]:
            raise ConfigError(f"loop.variants[{i}]", f"{name!r} is not a defined variant")
    for name in ("rls_pf", "kalman"):
        if name not in cfg["loop"]["variants"]:
            raise ConfigError("loop.variants", f"Tab. 1 in the closed loop needs {name!r}")
    for i, name in enumerate(cfg["loop"]["sweep_variants"]):
        if name != "oracle" and name not in cfg["variants"]:
            raise ConfigError(f"loop.sweep_variants[{i}]", f"{name!r} is not a defined variant")
    for i, pair in enumerate(cfg["metrics"]["ratios"]):
        for name in pair:
            if name not in cfg["variants"]:
                raise ConfigError(f"metrics.ratios[{i}]", f"{name!r} is not a defined variant")
    _check_fault_models(cfg, "measurement.faults", cfg["measurement"]["faults"])
    _check_airborne(cfg)
    _check_sensor(cfg)
    if cfg.get("_sweep_point") is None:
        _check_sweeps(cfg)
        _check_faults(cfg)
        _check_trajectories(cfg)
        if "identification" in cfg:
            from . import idstudy

            idstudy.check(cfg)
        if "baselines" in cfg:
            from . import baselines

            baselines.check(cfg)
    if round(steps) > 10**8:
        raise ConfigError(
            "frames.period_s", f"scenario.duration_s / period_s = {steps:g} frames is beyond 1e8"
        )


def _check_airborne(cfg: Mapping[str, Any]) -> None:
    """The platforms' spectra, ``loop.platform``, and the airborne study's names and sweeps."""
    from . import airborne

    platforms = cfg.get("platforms") or {}
    for name, spec in platforms.items():
        try:
            airborne.spec(spec)
        except ValueError as err:
            key, _, problem = str(err).partition(": ")
            where = f"platforms.{name}.{key.removeprefix('platform.')}"
            raise ConfigError(where, problem) from None
    name = cfg["loop"].get("platform")
    if name is not None and name not in platforms:
        raise ConfigError("loop.platform", f"{name!r} is not a platform of the platforms section")
    study = cfg.get("airborne")
    if study is None:
        return
    if study["platform"] not in platforms:
        raise ConfigError("airborne.platform", f"{study['platform']!r} is not a platform")
    for i, v in enumerate(study["variants"]):
        if v not in cfg["loop"]["variants"]:
            raise ConfigError(
                f"airborne.variants[{i}]", f"{v!r} is not in loop.variants (its still runs)"
            )
    if study["runs"] > cfg["monte_carlo"]["runs"]:
        raise ConfigError("airborne.runs", "more runs than monte_carlo.runs (Tab. 1's runs)")
    if cfg.get("_sweep_point") is None:
        _check_points(cfg, "airborne.sweeps", study.get("sweeps") or {})


def _check_sensor(cfg: Mapping[str, Any]) -> None:
    """The two-stage sensor's keys (``loop``) and the hand-over study (``airborne.handover``)."""
    from . import twostage

    loop = cfg["loop"]
    try:
        twostage.options({k: loop[k] for k in twostage.DEFAULTS if k in loop})
    except ValueError as err:
        key, _, problem = str(err).partition(" ")
        raise ConfigError(f"loop.{key}", problem) from None
    matrix = (cfg.get("airborne") or {}).get("matrix")
    if matrix:  # every variant may run in it: the baselines too
        _check_window(cfg, "airborne.matrix", matrix, ("oracle", *cfg["variants"]), "variants")
    study = (cfg.get("airborne") or {}).get("handover")
    if not study:
        return
    _check_window(cfg, "airborne.handover", study, cfg["loop"]["variants"], "loop.variants")
    for name, overrides in study["cases"].items():
        for key in overrides:
            if not key.startswith("loop."):
                raise ConfigError(f"airborne.handover.cases.{name}", f"{key!r} is not a loop key")
        try:
            point = apply_overrides(cfg, overrides)
        except KeyError as err:
            raise ConfigError(f"airborne.handover.cases.{name}", f"unknown key {err}") from None
        try:
            twostage.options({k: point["loop"][k] for k in twostage.DEFAULTS if k in point["loop"]})
        except ValueError as err:
            raise ConfigError(f"airborne.handover.cases.{name}", str(err)) from None


def _check_window(
    cfg: Mapping[str, Any], where: str, study: Mapping[str, Any], known: Any, known_name: str
) -> None:
    """An airborne study's conditions, variants (among ``known``), runs and window."""
    for i, cond in enumerate(study["conditions"]):
        if cond != "still" and cond not in cfg["airborne"]["stabilisation"]:
            raise ConfigError(
                f"{where}.conditions[{i}]",
                f"{cond!r} is neither still nor a mode of airborne.stabilisation",
            )
    for i, v in enumerate(study["variants"]):
        if v not in known:
            raise ConfigError(f"{where}.variants[{i}]", f"{v!r} is not in {known_name}")
    if study["runs"] > cfg["monte_carlo"]["runs"]:
        raise ConfigError(f"{where}.runs", "more runs than monte_carlo.runs")
    if study["duration_s"] > experiment_duration(cfg) * (1 + 1e-9):
        raise ConfigError(
            f"{where}.duration_s",
            f"longer than Tab. 1's trajectory ({experiment_duration(cfg):g} s), which it runs on",
        )


def _check_tuning(cfg: Mapping[str, Any]) -> None:
    """Every variant's ``tuned`` options have a grid in ``tuning.grids``, and nothing else."""
    for key, value in cfg["trackers"].items():
        if value == "tuned":
            raise ConfigError(f"trackers.{key}", "'tuned' is for a variant, not the default")
    grids = cfg["tuning"]["grids"]
    for name, spec in cfg["variants"].items():
        tuned = sorted(k for k, v in spec.items() if v == "tuned")
        if tuned and name not in grids:
            raise ConfigError(f"variants.{name}", f"{tuned[0]!r} is tuned: tuning.grids needs it")
    for name, grid in grids.items():
        if name not in cfg["variants"]:
            raise ConfigError(f"tuning.grids.{name}", f"{name!r} is not a variant")
        spec = cfg["variants"][name]
        tuned = {k for k, v in spec.items() if v == "tuned"}
        for key in sorted(set(grid) ^ tuned):
            problem = "is not a tuned option of" if key in grid else "is tuned but has no grid in"
            raise ConfigError(f"tuning.grids.{name}.{key}", f"{problem} variant {name!r}")


def _check_fault_models(cfg: Mapping[str, Any], where: str, faults: Mapping[str, Any]) -> None:
    """What the schema cannot say of a ``measurement.faults`` mapping (``where`` names it)."""
    blackout = faults.get("blackout")
    if blackout is not None:
        # The faults act on Tab. 1's runs: its trajectory's length and frames bound them.
        start, length = float(blackout["start_s"]), float(blackout["duration_s"])
        end, total, hold = start + length, experiment_duration(cfg), cfg["metrics"]["hold_s"]
        if end + hold > total * (1 + 1e-9):
            raise ConfigError(
                f"{where}.blackout",
                f"ends at {end:g} s, but the run ({total:g} s) must go on for metrics.hold_s = "
                f"{hold:g} s after it (the time to re-acquire in)",
            )
        h = frame_period(cfg)
        first = math.ceil(start / h - 1e-9)
        if first * h >= end - 1e-9 * h:
            raise ConfigError(
                f"{where}.blackout",
                f"[{start:g} s, {end:g} s) holds no sample of the {h:g} s sampling period",
            )
    student = faults.get("student_t")
    if student is not None and student["match"] == "std" and student["df"] <= 2:
        raise ConfigError(
            f"{where}.student_t.df",
            f"{student['df']!r}: Student-t noise has a finite std only for df > 2 "
            "(use match: scale for heavier tails)",
        )


def fault_variants(cfg: Mapping[str, Any]) -> dict[str, dict]:
    """The trackers of the fault scenarios: each ``faults.variants`` entry over its namesake.

    An entry named after a variant of the ``variants`` section overrides it (``{}`` keeps it
    as it is); any other entry is a new variant and names its ``method``.
    """
    return {
        name: {**cfg["variants"].get(name, {}), **spec}
        for name, spec in cfg["faults"]["variants"].items()
    }


def _check_faults(cfg: Mapping[str, Any]) -> None:
    from . import trackers

    for name, spec in fault_variants(cfg).items():
        where = f"faults.variants.{name}"
        if "method" not in spec:
            raise ConfigError(where, f"{name!r} is not a defined variant, so it needs a method")
        check_declared(where, spec, trackers.entry(spec["method"]).all_options())
        for key in sorted(k for k, v in spec.items() if v == "tuned"):
            raise ConfigError(
                f"{where}.{key}", "'tuned' is not available under the fault scenarios"
            )
        check_bounds(cfg, where, spec)
    for i, pair in enumerate(cfg["faults"]["ratios"]):
        for name in pair:
            if name not in cfg["faults"]["variants"]:
                raise ConfigError(f"faults.ratios[{i}]", f"{name!r} is not in faults.variants")
    for name, faults in cfg["faults"]["scenarios"].items():
        _check_fault_models(cfg, f"faults.scenarios.{name}", faults)


def _check_trajectories(cfg: Mapping[str, Any]) -> None:
    """The trajectories' cheap checks (no data loaded) and the real-motion study's variants."""
    entries = cfg.get("trajectories") or {}
    if entries and "real_motion" not in cfg:
        raise ConfigError("real_motion", "required key is missing (the trajectories need it)")
    for i, name in enumerate((cfg.get("real_motion") or {}).get("variants", [])):
        where = f"real_motion.variants[{i}]"
        if name not in cfg["variants"]:
            raise ConfigError(where, f"{name!r} is not a defined variant")
        if cfg["variants"][name].get("process_noise") == "tuned":
            raise ConfigError(where, f"{name!r} is tuned on the paper's path, not available here")
    study = cfg.get("real_motion") or {}
    for i, name in enumerate((study.get("closed") or {}).get("variants") or []):
        where = f"real_motion.closed.variants[{i}]"
        if name != "oracle" and name not in cfg["variants"]:
            raise ConfigError(where, f"{name!r} is not a defined variant (nor oracle)")
        if name != "oracle" and "tuned" in cfg["variants"][name].values():
            raise ConfigError(where, f"{name!r} is tuned on the paper's path, not available here")
    overrides = (study.get("closed") or {}).get("overrides") or {}
    for key in overrides:
        where = f"real_motion.closed.overrides.{key}"
        if not str(key).startswith("loop.") or key in ("loop.variants", "loop.sweeps"):
            raise ConfigError(where, "only the loop's own keys (loop.*) may be overridden here")
    if overrides:
        try:
            point = apply_overrides(cfg, overrides)
        except (KeyError, TypeError) as exc:
            raise ConfigError(
                "real_motion.closed.overrides", f"no config key {exc.args[0]!r} to override"
            ) from None
        try:
            validate({**point, "_sweep_point": True})
        except ConfigError as err:
            raise ConfigError("real_motion.closed.overrides", f"{err.key}: {err.problem}") from None
    interp = study.get("interpolation") or {}
    for i, name in enumerate(interp.get("variants") or []):
        if name not in study.get("variants", []):
            raise ConfigError(
                f"real_motion.interpolation.variants[{i}]",
                f"{name!r} is not in real_motion.variants (its open-loop tracks are compared)",
            )
    if interp and int(interp["runs"]) > int(study["runs"]):
        raise ConfigError(
            "real_motion.interpolation.runs",
            f"{interp['runs']} is more than the {study['runs']} runs of real_motion.runs",
        )
    if entries:
        from . import trajectory

        for name, spec in entries.items():
            trajectory.check(spec, name)


def sweep_point(cfg: Mapping[str, Any], name: str, index: int) -> dict:
    """The config of one sweep point: the overrides applied, the sweeps' run count."""
    point = apply_overrides(cfg, cfg["sweeps"]["points"][name][index])
    point["monte_carlo"] = {**point["monte_carlo"], "runs": cfg["sweeps"]["runs"]}
    return point


def fault_point(cfg: Mapping[str, Any], name: str) -> dict:
    """The config of one fault scenario.

    ``measurement.faults`` replaced by the scenario's, the sweeps' run count (the same noise
    realisations as every sweep point), and the fault trackers (:func:`fault_variants`) among
    the variants.
    """
    point = json.loads(json.dumps(cfg))
    point["measurement"]["faults"] = point["faults"]["scenarios"][name]
    point["monte_carlo"] = {**point["monte_carlo"], "runs": cfg["sweeps"]["runs"]}
    point["variants"] = {**point["variants"], **fault_variants(point)}
    return point


def variant_method(cfg: Mapping[str, Any], variant: str) -> str | None:
    """The tracker method a variant runs; None for the closed loop's ``oracle`` (no tracker)."""
    return None if variant == "oracle" else cfg["variants"][variant]["method"]


def sweep_track_key(point: Mapping[str, Any], variant: str) -> str:
    """A content key of one tracker run at a sweep point.

    Points whose tracker sees the same scenario, noise and parameters share the key, so the
    pipeline runs that tracker once.
    """
    spec = dict(point["variants"][variant])
    method = spec.pop("method")
    what = {
        "seed": point["seed"],
        "frames": point["frames"],
        "scenario": point["scenario"],
        "measurement": point["measurement"],
        "runs": point["monte_carlo"]["runs"],
        "method": method,
        "params": {**point["trackers"], **spec},
    }
    return hashlib.sha256(
        json.dumps(what, sort_keys=True, separators=(",", ":")).encode()
    ).hexdigest()[:16]


def loop_sweep_point(cfg: Mapping[str, Any], name: str, index: int) -> dict:
    """The config of one closed-loop sweep point (``loop.sweeps``), on the sweeps' run count."""
    point = apply_overrides(cfg, cfg["loop"]["sweeps"][name][index])
    point["monte_carlo"] = {**point["monte_carlo"], "runs": cfg["sweeps"]["runs"]}
    return point


def _check_sweeps(cfg: Mapping[str, Any]) -> None:
    for name in cfg["sweeps"]["variants"]:
        if name not in cfg["variants"]:
            raise ConfigError("sweeps.variants", f"{name!r} is not a defined variant")
    for section, sweeps in (("sweeps.points", cfg["sweeps"]["points"]),
                            ("loop.sweeps", cfg["loop"]["sweeps"])):
        _check_points(cfg, section, sweeps)


def _check_points(cfg: Mapping[str, Any], section: str, sweeps: Mapping[str, Any]) -> None:
    for name, points in sweeps.items():
        for i, overrides in enumerate(points):
            where = f"{section}.{name}[{i}]"
            _check_override_keys(where, overrides)
            try:
                point = apply_overrides(cfg, overrides)
            except (KeyError, TypeError) as exc:
                raise ConfigError(where, f"no config key {exc.args[0]!r} to override") from None
            try:
                validate({**point, "_sweep_point": True})
            except ConfigError as err:
                raise ConfigError(where, f"{err.key}: {err.problem}") from None


def _check_override_keys(where: str, overrides: Mapping[str, Any]) -> None:
    """An override of a key that moved names the key's new place."""
    for key in overrides:
        err = moved_key(str(key))
        if err is not None:
            raise ConfigError(where, f"{err.key}: {err.problem}")


def load(*paths: str | Path) -> dict:
    """Read and validate a config file, or several merged in order.

    Parameters
    ----------
    *paths
        YAML files laid out as ``config/config.yaml`` (default: that file). With several, each
        is merged over the ones before it (:func:`merge`, as ``snakemake --configfile`` does
        over the workflow's default); a single argument may join several with ``os.pathsep``.

    Returns
    -------
    dict
        The validated config.

    Raises
    ------
    ConfigError
        If a file is missing, empty, not YAML, or the result is not a valid config.
    """
    files = [f for p in (paths or (DEFAULT_CONFIG,)) for f in split_paths(p)]
    cfg = read_file(files[0])
    for f in files[1:]:
        over = read_file(f)
        if not isinstance(over, Mapping) or not isinstance(cfg, Mapping):
            raise ConfigError(str(f), "expected a mapping of keys")
        cfg = merge(cfg, over)
    if _validated_already(cfg):
        return dict(cfg)
    return validate(cfg)


#: The workflow sets this to the :func:`config_hash` of the config it has validated; a job whose
#: files resolve to the same config skips validating it again (most of a short job's start-up).
VALIDATED_ENV = "APTRACK_CONFIG_VALIDATED"


def _validated_already(cfg: Any) -> bool:
    stamp = os.environ.get(VALIDATED_ENV)
    if not stamp or not isinstance(cfg, Mapping):
        return False
    try:
        return config_hash(cfg) == stamp
    except (TypeError, ValueError):  # NaN or a value JSON cannot hold: validate() names it
        return False


def section_json(cfg: Mapping[str, Any], *keys: str) -> str:
    """Canonical JSON of some top-level sections: what a pipeline stage depends on."""
    return json.dumps({k: cfg[k] for k in keys}, sort_keys=True, separators=(",", ":"))


_LINE = re.compile(r"^(?P<indent> *)(?P<dash>- )?(?P<body>[^#]*?)\s*(?:#\s?(?P<reason>.*))?$")


def reasons(path: str | Path = DEFAULT_CONFIG) -> dict[str, str]:
    """The reason recorded for each key of a config file: the comment on the key's line.

    Keys are dotted paths (``scenario.geometry.L_m``; list items as ``segments[0]``), in the
    order of the file.
    """
    out: dict[str, str] = {}
    stack: list[tuple[int, Any]] = []  # (indent, key) of the enclosing mappings
    counters: dict[tuple, int] = {}
    for raw in Path(path).read_text().splitlines():
        m = _LINE.match(raw)
        if not m or not (m["body"] or m["dash"]):
            continue
        indent = len(m["indent"])
        while stack and stack[-1][0] >= indent:
            stack.pop()
        parents = [k for _, k in stack]
        if m["dash"]:
            # A list item belongs to the last key opened above it.
            slot = tuple(parents)
            counters[slot] = counters.get(slot, -1) + 1
            keypath = [*parents, counters[slot]]
        else:
            key, _, value_text = m["body"].partition(":")
            keypath = [*parents, key.strip()]
            if not value_text.strip():
                stack.append((indent, key.strip()))
        if m["reason"] is not None:
            out[dotted_key(keypath)] = m["reason"].strip()
    return out


def _lookup(cfg: Any, key: str) -> Any:
    for part in re.findall(r"[^.\[\]]+|\[\d+\]", key):
        cfg = cfg[int(part[1:-1])] if part.startswith("[") else cfg[part]
    return cfg


def open_choices(cfg: Mapping[str, Any], path: str | Path = DEFAULT_CONFIG) -> list[dict]:
    """The table of open choices: every commented key, its value as run, and its reason.

    The reason is the comment on the key's line in ``path``, or, for a key that file does not
    comment (a config written by a program, say), in the default ``config/config.yaml``. The
    value is taken from ``cfg``, the resolved config, so the table shows what was run.

    Returns
    -------
    list of dict
        Rows with ``key``, ``value`` (YAML flow style) and ``reason``.
    """
    why = reasons(DEFAULT_CONFIG)
    for each in split_paths(path):
        if each.resolve() != DEFAULT_CONFIG.resolve():
            why.update(reasons(each))
    rows = []
    for key, reason in why.items():
        try:
            value = _lookup(cfg, key)
        except (KeyError, IndexError, TypeError):
            continue
        shown = yaml.safe_dump(value, default_flow_style=True, width=10**6).strip()
        rows.append({"key": key, "value": shown.removesuffix("...").strip(), "reason": reason})
    return rows
