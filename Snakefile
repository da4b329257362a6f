"""aptrack pipeline: Cao & Guo (2015) replicated, from config/config.yaml to report/report.html.

The config is `config/config.yaml`, with files given as `--configfile FILE` merged over it
(Snakemake's own way), or another file given as `--config configfile=PATH` in its place (what
`make report CONFIG=PATH` does); the jobs read the same files through $APTRACK_CONFIG. It is
validated by aptrack first (one-line errors, no output written), then by
snakemake.utils.validate against config/schema.yaml. Every rule is a one-line
call of the package; the package modules a rule uses are inputs, so editing them reruns it, and
the config sections it reads are params, so changing one reruns only the rules that read it.
"""

import json
import os
import sys
from pathlib import Path

import snakemake.common.configfile
from snakemake.exceptions import WorkflowError
from snakemake.utils import min_version, validate

from aptrack import config as aptrack_config
from aptrack import deps as aptrack_deps
from aptrack import scheduling as aptrack_scheduling
from aptrack import schemacache as aptrack_schemacache

min_version("9.0")

# Snakemake 9 re-scans the waiting jobs ever more often as a run goes on (aptrack.scheduling).
aptrack_scheduling.one_reevaluation_timer()

BASE = Path(workflow.basedir)
DEFAULT_CONFIG = BASE / "config" / "config.yaml"
# Two ways to run on another config. `snakemake --configfile FILE` (Snakemake's own): FILE is
# merged over the default, key by key, as Snakemake merges it. `--config configfile=FILE` (what
# `make report CONFIG=FILE` does): FILE replaces the default whole. Other `--config key=value`
# overrides are refused: the jobs read the config from its files, so it must live in files.
# The default is merged here rather than by a `configfile:` directive, which would make
# Snakemake print a line of its own before any one-line config error.
_overrides = dict(workflow.config_settings.overwrite_config)
_files = [str(Path(f).resolve()) for f in workflow.overwrite_configfiles]
if "configfile" in _overrides:
    CONFIG_FILES = [str(Path(_overrides.pop("configfile")).resolve())]
else:
    CONFIG_FILES = [str(DEFAULT_CONFIG), *_files]
_from_files = {}
for _f in _files:
    _from_files = aptrack_config.merge(_from_files, snakemake.common.configfile.load_configfile(_f))
# Compared as JSON, where NaN equals NaN (a NaN is then refused below, naming its key).
_extra = sorted(
    k
    for k in _overrides
    if json.dumps(_overrides[k], sort_keys=True) != json.dumps(_from_files.get(k), sort_keys=True)
)
if _extra:
    print(
        f"config error: {_extra[0]}: command-line overrides are not supported; "
        "put them in a file and pass --configfile FILE",
        file=sys.stderr,
    )
    sys.exit(2)
try:
    CFG = aptrack_config.load(*CONFIG_FILES)
except aptrack_config.ConfigError as err:
    print(err, file=sys.stderr)
    sys.exit(2)
# The jobs read the same files: told the hash of what was validated here, they skip doing it
# again (before Snakemake's validate below, which fills in the schema's defaults).
os.environ[aptrack_config.VALIDATED_ENV] = aptrack_config.config_hash(CFG)
with aptrack_schemacache.schema_parsed_once():  # see the module: 1.2 s of each start
    validate(CFG, str(BASE / "config" / "schema.yaml"))
# The jobs find the config through the environment, not a param or an input: a rule reruns when
# the sections it reads change (its ``cfg`` param), not when the file's path or another key does.
os.environ["APTRACK_CONFIG"] = os.pathsep.join(CONFIG_FILES)


envvars:
    "APTRACK_CONFIG",
    "APTRACK_CONFIG_VALIDATED",

ENV = "envs/aptrack.yaml"


PACKAGE = (BASE / "src" / "aptrack").resolve()


COMPILED = "data/compiled.csv"

try:
    ALL_CORES = workflow.cores
except WorkflowError:  # no --cores (--rulegraph, --lint): no job runs, any count will do
    ALL_CORES = 1


def code(*entries, kernel=True):
    """The package files a rule runs: the CLI and what every job runs, plus the entries' imports.

    An entry is a module (``"scenario.py"``), a subpackage (``"trackers"``: all its modules) or a
    script outside the package (``"notebooks/report.py"``); aptrack.deps adds every package
    module the entries import, transitively, so a module added to the package is an input of
    each rule whose code imports it, with no edit here. The imports of the CLI and the config are
    not followed: the CLI imports each stage's modules inside its subcommand (the rule names
    them; a test checks it), and the config's validation reads the tracker registry, which
    decides whether a job runs, not what it writes. A rule whose code includes the compiled
    kernel (fastpf) also waits for the ``compile`` rule, unless ``kernel`` is false: the rule
    itself, and jobs whose variants all run without the kernel (see :func:`kernel`).
    """
    base = [str(PACKAGE / m) for m in ("__init__.py", "__main__.py", "cli.py", "config.py")]
    stop = ("aptrack.cli", "aptrack.config")
    found = aptrack_deps.files(
        "store.py", "rng.py", *entries, base=BASE, stop=stop, package=PACKAGE
    )
    files = sorted({*base, *found})
    return files + [COMPILED] if kernel and str(PACKAGE / "fastpf.py") in files else files


def sections(*keys):
    """The config sections a rule reads, as canonical JSON (a rerun trigger)."""
    return aptrack_config.section_json(CFG, *keys)


VARIANTS = sorted(CFG["variants"])


def kernel(*variants, cfg=CFG):
    """Whether a job running these variants (of ``cfg``) calls the compiled kernel.

    Only such jobs wait for ``compile``: the Kalman family and the oracle never call it, so
    their jobs start while it runs (on a clean clone, the first half-minute of the run).
    """
    from aptrack import trackers as aptrack_trackers

    methods = {aptrack_config.variant_method(cfg, v) for v in variants}
    return any("numba" in aptrack_trackers.REGISTRY[m].engines for m in methods if m)


# `snakemake --report FILE` (`make workflow-report`): Snakemake's own report of the run, listing
# the outputs marked report() below (the figures, Tab. 1, the replication report) with captions.
report: "captions/workflow.rst"


rule all:
    default_target: True
    input:
        "report/report.html",


# numba compiles the kernels on first use into its cache beside the source. Compiled once here,
# before the jobs that use them, they are loaded by every later job instead of being compiled by
# each job of the first wave at once (on a cluster: into one shared directory). The marker's
# content is fixed, so the data stay byte-identical.
rule compile:
    input:
        code("trackers", kernel=False),
    output:
        COMPILED,
    log:
        "logs/compile.log",
    benchmark:
        "logs/benchmarks/compile.tsv"
    conda:
        ENV
    shell:
        "python -m aptrack compile --out {output:q} > {log:q} 2>&1"


rule scenario:
    input:
        code("scenario.py"),
    output:
        "data/scenario.csv",
    params:
        cfg=sections("frames", "scenario"),
    log:
        "logs/scenario.log",
    benchmark:
        "logs/benchmarks/scenario.tsv"
    conda:
        ENV
    shell:
        "python -m aptrack scenario --out {output:q} > {log:q} 2>&1"


rule measure:
    input:
        code("measure.py", "scenario.py"),
        scenario="data/scenario.csv",
    output:
        "data/measurements.npz",
    params:
        cfg=sections("seed", "measurement", "monte_carlo"),
    log:
        "logs/measure.log",
    benchmark:
        "logs/benchmarks/measure.tsv"
    conda:
        ENV
    shell:
        "python -m aptrack measure --scenario {input.scenario:q} --out {output:q} > {log:q} 2>&1"


def tuned(variant):
    return any(v == "tuned" for v in CFG["variants"][variant].values())


rule tune:
    input:
        code("evaluate.py", "experiment.py", "trackers", "model.py", "identify.py", "particle.py",
             "measure.py", kernel=kernel(*CFG["tuning"]["grids"])),
        scenario="data/scenario.csv",
    output:
        "data/tuning.csv",
    params:
        cfg=sections(
            "seed", "frames", "scenario", "measurement", "trackers", "tuning", "variants", "metrics"
        ),
    log:
        "logs/tune.log",
    benchmark:
        "logs/benchmarks/tune.tsv"
    conda:
        ENV
    shell:
        "python -m aptrack tune --scenario {input.scenario:q} --out {output:q} > {log:q} 2>&1"


rule track:
    input:
        lambda w: code("experiment.py", "trackers", kernel=kernel(w.variant)),
        measurements="data/measurements.npz",
        tuning=lambda w: ["data/tuning.csv"] if tuned(w.variant) else [],
    output:
        "data/tracks/{variant}.npz",
    wildcard_constraints:
        variant="|".join(VARIANTS),
    params:
        cfg=lambda w: aptrack_config.section_json(
            {**CFG, "variant": CFG["variants"][w.variant]},
            "seed", "frames", "scenario", "trackers", "variant",
        ),
        tuning=lambda w, input: f"--tuning {input.tuning[0]}" if input.tuning else "",
    log:
        "logs/track/{variant}.log",
    benchmark:
        "logs/benchmarks/track_{variant}.tsv"
    conda:
        ENV
    shell:
        "python -m aptrack track --variant {wildcards.variant} --measurements {input.measurements:q}"
        " {params.tuning} --out {output:q} > {log:q} 2>&1"


rule metrics:
    input:
        code("evaluate.py", "experiment.py", "metrics.py", "report.py"),
        paper=str(BASE / "data" / "paper" / "tab1.csv"),
        measurements="data/measurements.npz",
        tracks=expand("data/tracks/{variant}.npz", variant=VARIANTS),
    output:
        indicators="data/main/indicators.csv",
        tab1="data/main/tab1.csv",
        ratios="data/main/ratios.csv",
        runs="data/indicators_runs.npz",
        fig4="data/fig4.npz",
    params:
        cfg=sections("seed", "frames", "scenario", "metrics"),
    log:
        "logs/metrics.log",
    benchmark:
        "logs/benchmarks/metrics.tsv"
    conda:
        ENV
    shell:
        "python -m aptrack metrics --measurements {input.measurements:q} --tracks {input.tracks:q}"
        " --indicators {output.indicators:q} --tab1 {output.tab1:q} --ratios {output.ratios:q}"
        " --runs {output.runs:q} --fig4-data {output.fig4:q} > {log:q} 2>&1"


LOOP_VARIANTS = list(CFG["loop"]["variants"])


def loop_tuned(variant):
    return variant != "oracle" and tuned(variant)


rule closed:
    input:
        lambda w: code("experiment.py", "loop.py", "trackers", kernel=kernel(w.variant)),
        measurements="data/measurements.npz",
        tuning=lambda w: ["data/tuning.csv"] if loop_tuned(w.variant) else [],
    output:
        "data/closed/tracks/{variant}.npz",
    wildcard_constraints:
        variant="|".join(LOOP_VARIANTS),
    params:
        cfg=lambda w: aptrack_config.section_json(
            {**CFG, "variant": CFG["variants"].get(w.variant, "oracle")},
            "seed", "frames", "scenario", "measurement", "trackers", "loop", "variant",
        ),
        tuning=lambda w, input: f"--tuning {input.tuning[0]}" if input.tuning else "",
    log:
        "logs/closed/{variant}.log",
    benchmark:
        "logs/benchmarks/closed_{variant}.tsv"
    conda:
        ENV
    shell:
        "python -m aptrack closed --variant {wildcards.variant}"
        " --measurements {input.measurements:q} {params.tuning} --out {output:q} > {log:q} 2>&1"


rule closed_metrics:
    input:
        code("evaluate.py", "experiment.py", "metrics.py", "report.py", "metric_choices.py",
             "scenario.py", "trajectory.py"),
        paper=str(BASE / "data" / "paper" / "tab1.csv"),
        measurements="data/measurements.npz",
        trajectory="data/scenario.csv",
        tracks=expand("data/closed/tracks/{variant}.npz", variant=LOOP_VARIANTS),
    output:
        indicators="data/closed/indicators.csv",
        ratios="data/closed/ratios.csv",
        tab1="data/closed/tab1.csv",
        fig4="data/closed/fig4.npz",
        choices="data/closed/metric_choices.csv",
    params:
        cfg=sections("seed", "frames", "scenario", "metrics"),
    log:
        "logs/closed_metrics.log",
    benchmark:
        "logs/benchmarks/closed_metrics.tsv"
    conda:
        ENV
    shell:
        "python -m aptrack closed-metrics --measurements {input.measurements:q}"
        " --tracks {input.tracks:q} --indicators {output.indicators:q}"
        " --ratios {output.ratios:q} --tab1 {output.tab1:q} --fig4-data {output.fig4:q}"
        " --choices {output.choices:q} --trajectory {input.trajectory:q} > {log:q} 2>&1"


LOOP_SWEEP_POINTS = [
    (name, i) for name, points in CFG["loop"]["sweeps"].items() for i in range(len(points))
]


rule closed_sweep:
    input:
        code("experiment.py", "loop.py", "trackers", "measure.py", "scenario.py"),
    output:
        indicators="data/closed/sweeps/{sweep}/{point}_indicators.csv",
        ratios="data/closed/sweeps/{sweep}/{point}_ratios.csv",
    wildcard_constraints:
        sweep="[A-Za-z][A-Za-z0-9_]*",
        point="[0-9]+",
    params:
        cfg=lambda w: aptrack_config.section_json(
            aptrack_config.loop_sweep_point(CFG, w.sweep, int(w.point)),
            "seed", "frames", "scenario", "measurement", "trackers", "variants", "loop",
            "monte_carlo", "metrics",
        ),
    log:
        "logs/closed/sweep_{sweep}_{point}.log",
    benchmark:
        "logs/benchmarks/closed_sweep_{sweep}_{point}.tsv"
    conda:
        ENV
    shell:
        "python -m aptrack closed-sweep --sweep {wildcards.sweep} --point {wildcards.point}"
        " --indicators {output.indicators:q} --ratios {output.ratios:q} > {log:q} 2>&1"


# The terminal on a moving base (aptrack.airborne_study): the `airborne` variants with the
# platform still and moving, paired with Tab. 1's closed loop at the main point and rerun still
# at each `airborne.sweeps` point; the link figure beside Tab. 1. No `airborne` section: no jobs.
AIRBORNE = CFG.get("airborne")
AIRBORNE_POINTS = (
    [("main", 0)]
    + [(n, i) for n, points in AIRBORNE["sweeps"].items() for i in range(len(points))]
    if AIRBORNE
    else []
)
AIRBORNE_FILES = {
    kind: [f"data/airborne/{n}/{i}_{kind}.csv" for n, i in AIRBORNE_POINTS]
    for kind in ("indicators", "ratios", "rejection")
}


def airborne_tuned():
    return bool(AIRBORNE) and any(loop_tuned(v) for v in AIRBORNE["variants"])


rule airborne:
    input:
        code("airborne_study.py", "experiment.py", "loop.py", "trackers"),
        measurements="data/measurements.npz",
        still=lambda w: (
            [f"data/closed/tracks/{v}.npz" for v in AIRBORNE["variants"]]
            if w.sweep == "main"
            else []
        ),
        tuning=lambda w: ["data/tuning.csv"] if airborne_tuned() else [],
    output:
        indicators="data/airborne/{sweep}/{point}_indicators.csv",
        ratios="data/airborne/{sweep}/{point}_ratios.csv",
        rejection="data/airborne/{sweep}/{point}_rejection.csv",
    wildcard_constraints:
        sweep="[A-Za-z][A-Za-z0-9_]*",
        point="[0-9]+",
    params:
        cfg=sections(
            "seed", "frames", "scenario", "measurement", "trackers", "variants", "loop", "metrics",
            "monte_carlo", *(["platforms", "airborne"] if AIRBORNE else []),
        ),
        tuning=lambda w, input: f"--tuning {input.tuning[0]}" if input.tuning else "",
    log:
        "logs/airborne/{sweep}_{point}.log",
    benchmark:
        "logs/benchmarks/airborne_{sweep}_{point}.tsv"
    conda:
        ENV
    shell:
        "python -m aptrack airborne --sweep {wildcards.sweep} --point {wildcards.point}"
        " --measurements {input.measurements:q} --still {input.still:q} {params.tuning}"
        " --indicators {output.indicators:q} --ratios {output.ratios:q}"
        " --rejection {output.rejection:q} > {log:q} 2>&1"


# The two-stage sensor's hand-over (aptrack.twostage): airborne.handover's cases, single camera
# and two-stage, and airborne.matrix's every tracker still and moving, with and without the
# coarse camera, one job (a header-only matrix.csv without airborne.matrix). No
# airborne.handover: no job.
HANDOVER = (
    ["data/airborne/handover.csv", "data/airborne/matrix.csv"]
    if AIRBORNE and AIRBORNE.get("handover")
    else []
)


def handover_tuned():
    variants = [*AIRBORNE["handover"]["variants"], *(AIRBORNE.get("matrix") or {}).get(
        "variants", [])] if HANDOVER else []
    return any(loop_tuned(v) for v in variants)


rule airborne_handover:
    input:
        code("airborne_study.py", "experiment.py", "loop.py", "twostage.py", "trackers"),
        measurements="data/measurements.npz",
        tuning=lambda w: ["data/tuning.csv"] if handover_tuned() else [],
    output:
        handover="data/airborne/handover.csv",
        matrix="data/airborne/matrix.csv",
    params:
        cfg=sections(
            "seed", "frames", "scenario", "measurement", "trackers", "variants", "loop", "metrics",
            "monte_carlo", *(["platforms", "airborne"] if AIRBORNE else []),
        ),
        tuning=lambda w, input: f"--tuning {input.tuning[0]}" if input.tuning else "",
    log:
        "logs/airborne_handover.log",
    benchmark:
        "logs/benchmarks/airborne_handover.tsv"
    conda:
        ENV
    shell:
        "python -m aptrack airborne-handover --measurements {input.measurements:q}"
        " {params.tuning} --out {output.handover:q} --matrix {output.matrix:q} > {log:q} 2>&1"


rule airborne_figure:
    input:
        code("airborne_plots.py", "plots.py"),
        indicators="data/airborne/main/0_indicators.csv",
    output:
        png=report("figures/airborne_link.png", caption="captions/airborne_link.rst",
                   category="Figures"),
        svg="figures/airborne_link.svg",
    params:
        cfg=sections("airborne", "figures") if AIRBORNE else "",
    log:
        "logs/airborne_figure.log",
    conda:
        ENV
    shell:
        "python -m aptrack airborne-figure --indicators {input.indicators:q}"
        " --out {output.png:q} > {log:q} 2>&1"


rule tab1:
    input:
        code(),
        open="data/main/tab1.csv",
        closed="data/closed/tab1.csv",
    output:
        report("data/tab1.csv", caption="captions/tab1.rst", category="Tab. 1"),
    log:
        "logs/tab1.log",
    conda:
        ENV
    shell:
        "python -m aptrack tab1 --open {input.open:q} --closed {input.closed:q} --out {output:q}"
        " > {log:q} 2>&1"


SWEEP_POINTS = [
    (name, i) for name, points in CFG["sweeps"]["points"].items() for i in range(len(points))
]
FAULTS = list(CFG["faults"]["scenarios"])
FAULT_VARIANTS = list(CFG["faults"]["variants"])
# Each tracker run of the sweeps and the fault scenarios, keyed by what it sees: points that
# change nothing a tracker reads (the Kalman's q, for the PF) share its run instead of repeating
# it, and the no-fault reference shares the default sweep point's runs. The value is the
# sweep-track arguments of the first job with the key.
SWEEP_TRACK = {}
SWEEP_KEYS = {}
# Whether each key's run calls the compiled kernel (waits for ``compile``).
SWEEP_KERNEL = {}
for _name, _i in SWEEP_POINTS:
    _point = aptrack_config.sweep_point(CFG, _name, _i)
    for _variant in CFG["sweeps"]["variants"]:
        _key = aptrack_config.sweep_track_key(_point, _variant)
        SWEEP_TRACK.setdefault(_key, f"--sweep {_name} --point {_i} --variant {_variant}")
        SWEEP_KERNEL.setdefault(_key, kernel(_variant, cfg=_point))
        SWEEP_KEYS[(_name, _i, _variant)] = _key
FAULT_KEYS = {}
for _fault in FAULTS:
    _point = aptrack_config.fault_point(CFG, _fault)
    for _variant in FAULT_VARIANTS:
        _key = aptrack_config.sweep_track_key(_point, _variant)
        SWEEP_TRACK.setdefault(_key, f"--fault {_fault} --variant {_variant}")
        SWEEP_KERNEL.setdefault(_key, kernel(_variant, cfg=_point))
        FAULT_KEYS[(_fault, _variant)] = _key


rule sweep_track:
    input:
        lambda w: code("experiment.py", "trackers", kernel=SWEEP_KERNEL[w.key]),
    output:
        "data/sweeps/tracks/{key}.npz",
    wildcard_constraints:
        key="[0-9a-f]{16}",
    params:
        job=lambda w: SWEEP_TRACK[w.key],
    log:
        "logs/sweeps/track_{key}.log",
    benchmark:
        "logs/benchmarks/sweep_track_{key}.tsv"
    conda:
        ENV
    shell:
        "python -m aptrack sweep-track {params.job} --out {output:q} > {log:q} 2>&1"


def sweep_tracks(wildcards):
    return {
        v: f"data/sweeps/tracks/{SWEEP_KEYS[(wildcards.sweep, int(wildcards.point), v)]}.npz"
        for v in CFG["sweeps"]["variants"]
    }


rule sweep:
    input:
        unpack(sweep_tracks),
        code=code("evaluate.py", "experiment.py", "metrics.py", "measure.py", "scenario.py"),
    output:
        indicators="data/sweeps/{sweep}/{point}_indicators.csv",
        ratios="data/sweeps/{sweep}/{point}_ratios.csv",
    wildcard_constraints:
        sweep="[A-Za-z][A-Za-z0-9_]*",
        point="[0-9]+",
    params:
        cfg=lambda w: aptrack_config.section_json(
            aptrack_config.sweep_point(CFG, w.sweep, int(w.point)),
            "seed", "frames", "scenario", "measurement", "monte_carlo", "metrics",
        )
        + aptrack_config.section_json(CFG, "sweeps"),
        tracks=lambda w, input: " ".join(f"{v}={input[v]}" for v in CFG["sweeps"]["variants"]),
    log:
        "logs/sweeps/{sweep}_{point}.log",
    benchmark:
        "logs/benchmarks/sweep_{sweep}_{point}.tsv"
    conda:
        ENV
    shell:
        "python -m aptrack sweep --sweep {wildcards.sweep} --point {wildcards.point}"
        " --tracks {params.tracks} --indicators {output.indicators:q} --ratios {output.ratios:q}"
        " > {log:q} 2>&1"


def fault_tracks(wildcards):
    return {
        v: f"data/sweeps/tracks/{FAULT_KEYS[(wildcards.fault, v)]}.npz" for v in FAULT_VARIANTS
    }


rule fault:
    input:
        unpack(fault_tracks),
        code=code("evaluate.py", "experiment.py", "metrics.py", "measure.py", "scenario.py"),
    output:
        indicators="data/faults/{fault}_indicators.csv",
        ratios="data/faults/{fault}_ratios.csv",
    wildcard_constraints:
        fault="|".join(FAULTS),
    params:
        cfg=lambda w: aptrack_config.section_json(
            aptrack_config.fault_point(CFG, w.fault),
            "seed", "frames", "scenario", "measurement", "monte_carlo", "metrics",
        )
        + aptrack_config.section_json(
            {"faults": {k: CFG["faults"][k] for k in ("variants", "ratios")}, "order": FAULTS},
            "faults", "order",
        ),
        tracks=lambda w, input: " ".join(f"{v}={input[v]}" for v in FAULT_VARIANTS),
    log:
        "logs/faults/{fault}.log",
    benchmark:
        "logs/benchmarks/fault_{fault}.tsv"
    conda:
        ENV
    shell:
        "python -m aptrack fault --fault {wildcards.fault} --tracks {params.tracks}"
        " --indicators {output.indicators:q} --ratios {output.ratios:q} > {log:q} 2>&1"


rule collect:
    input:
        code(),
        main_indicators="data/main/indicators.csv",
        main_ratios="data/main/ratios.csv",
        sweep_indicators=[f"data/sweeps/{n}/{i}_indicators.csv" for n, i in SWEEP_POINTS],
        sweep_ratios=[f"data/sweeps/{n}/{i}_ratios.csv" for n, i in SWEEP_POINTS],
        fault_indicators=[f"data/faults/{f}_indicators.csv" for f in FAULTS],
        fault_ratios=[f"data/faults/{f}_ratios.csv" for f in FAULTS],
        loop_indicators=[
            f"data/closed/sweeps/{n}/{i}_indicators.csv" for n, i in LOOP_SWEEP_POINTS
        ],
        loop_ratios=[f"data/closed/sweeps/{n}/{i}_ratios.csv" for n, i in LOOP_SWEEP_POINTS],
    output:
        indicators="data/indicators.csv",
        ratios="data/ratios.csv",
    log:
        "logs/collect.log",
    benchmark:
        "logs/benchmarks/collect.tsv"
    conda:
        ENV
    shell:
        "python -m aptrack collect --main-indicators {input.main_indicators:q}"
        " --main-ratios {input.main_ratios:q}"
        " --sweep-indicators {input.sweep_indicators:q} {input.fault_indicators:q}"
        " {input.loop_indicators:q}"
        " --sweep-ratios {input.sweep_ratios:q} {input.fault_ratios:q} {input.loop_ratios:q}"
        " --indicators {output.indicators:q} --ratios {output.ratios:q} > {log:q} 2>&1"


rule fig4:
    input:
        code("plots.py", "scenario.py", "trajectory.py"),
        data="data/fig4.npz",
        trajectory="data/scenario.csv",
    output:
        png=report(
            "figures/fig4_tracking_error.png", caption="captions/fig4.rst", category="Figures"
        ),
        svg="figures/fig4_tracking_error.svg",
    params:
        cfg=sections("frames", "scenario", "metrics", "figures"),
    log:
        "logs/fig4.log",
    benchmark:
        "logs/benchmarks/fig4.tsv"
    conda:
        ENV
    shell:
        "python -m aptrack fig4 --data {input.data:q} --trajectory {input.trajectory:q}"
        " --out {output.png:q} > {log:q} 2>&1"


rule fig4_closed:
    input:
        code("plots.py", "scenario.py", "trajectory.py"),
        data="data/closed/fig4.npz",
        trajectory="data/scenario.csv",
    output:
        png="figures/fig4_closed.png",
        svg="figures/fig4_closed.svg",
    params:
        cfg=sections("frames", "scenario", "metrics", "figures"),
    log:
        "logs/fig4_closed.log",
    conda:
        ENV
    shell:
        "python -m aptrack fig4 --data {input.data:q} --trajectory {input.trajectory:q}"
        " --out {output.png:q} > {log:q} 2>&1"


rule baseline_ratios:
    input:
        code("evaluate.py"),
        runs="data/indicators_runs.npz",
    output:
        "data/baselines/ratios.csv",
    params:
        cfg=sections("seed", "frames", "scenario", "metrics"),
    log:
        "logs/baseline_ratios.log",
    benchmark:
        "logs/benchmarks/baseline_ratios.tsv"
    conda:
        ENV
    shell:
        "python -m aptrack baseline-ratios --runs {input.runs:q} --out {output:q} > {log:q} 2>&1"


# The baselines' parameter sweep (config section `baselines`, optional): every point tracked
# open loop on Tab. 1's first runs in one job (a point at a variant's configured setting is read
# from Tab. 1's per-run indicators), and its figure drawn by another.
BASELINES = CFG.get("baselines")
BASELINE_SWEEP = (
    ["data/baselines/sweep.csv", "figures/baseline_sweep.png"] if BASELINES else []
)


rule baseline_sweep:
    input:
        code("baselines.py", kernel=kernel(*(s["variant"] for s in BASELINES["sweeps"].values()))
             if BASELINES else False),
        measurements="data/measurements.npz",
        runs="data/indicators_runs.npz",
    output:
        "data/baselines/sweep.csv",
    params:
        cfg=sections("seed", "frames", "scenario", "trackers", "variants", "metrics", "baselines"),
    log:
        "logs/baseline_sweep.log",
    benchmark:
        "logs/benchmarks/baseline_sweep.tsv"
    conda:
        ENV
    shell:
        "python -m aptrack baseline-sweep --measurements {input.measurements:q}"
        " --runs {input.runs:q} --out {output:q} > {log:q} 2>&1"


rule baseline_sweep_figure:
    input:
        code("plots_baselines.py", "plots.py"),
        sweep="data/baselines/sweep.csv",
    output:
        png=report(
            "figures/baseline_sweep.png", caption="captions/baseline_sweep.rst", category="Figures"
        ),
        svg="figures/baseline_sweep.svg",
    params:
        cfg=sections("metrics", "figures"),
    log:
        "logs/baseline_sweep_figure.log",
    benchmark:
        "logs/benchmarks/baseline_sweep_figure.tsv"
    conda:
        ENV
    shell:
        "python -m aptrack baseline-sweep-figure --sweep {input.sweep:q} --out {output.png:q}"
        " > {log:q} 2>&1"


# The report's forest plots, one job each, drawn from ratio files that exist anyway: no tracking.
FORESTS = {
    "comparison": {"open": "data/main/ratios.csv", "closed": "data/closed/ratios.csv"},
    "loop_sweeps": {"sweeps": "data/ratios.csv", "closed": "data/closed/ratios.csv"},
    "sweeps": {"sweeps": "data/ratios.csv"},
    "faults": {"sweeps": "data/ratios.csv"},
    "baselines": {"baselines": "data/baselines/ratios.csv"},
    **({"trajectories": {"trajectories": "data/trajectories/ratios.csv",
                         "trajectories_closed": "data/trajectories/closed/ratios.csv"}}
       if CFG.get("trajectories") else {}),
}


FOREST_SECTIONS = {"comparison": ("loop",), "loop_sweeps": ("loop",), "faults": ("faults",)}


rule forest:
    input:
        unpack(lambda w: FORESTS[w.kind]),
        code=code("forests.py", "plots.py", "report.py"),
        paper=str(BASE / "data" / "paper" / "tab1.csv"),
    output:
        png=report(
            "figures/forest_{kind}.png", caption="captions/forest.rst", category="Figures"
        ),
        svg="figures/forest_{kind}.svg",
    wildcard_constraints:
        kind="|".join(FORESTS),
    params:
        # Only the sections a kind reads: a fault's setting redraws the faults' forest alone.
        cfg=lambda w: sections("metrics", "figures", *FOREST_SECTIONS.get(w.kind, ())),
        files=lambda w, input: " ".join(
            f"--{role.replace('_', '-')} {input[role]}" for role in FORESTS[w.kind]
        ),
    log:
        "logs/forest_{kind}.log",
    benchmark:
        "logs/benchmarks/forest_{kind}.tsv"
    conda:
        ENV
    shell:
        "python -m aptrack forest --kind {wildcards.kind} {params.files} --out {output.png:q}"
        " > {log:q} 2>&1"


rule fig3:
    input:
        code("scenario.py", "plots.py"),
        scenario="data/scenario.csv",
    output:
        png=report(
            "figures/fig3_trajectory.png", caption="captions/fig3.rst", category="Figures"
        ),
        svg="figures/fig3_trajectory.svg",
    params:
        cfg=sections("frames", "scenario", "figures"),
    log:
        "logs/fig3.log",
    benchmark:
        "logs/benchmarks/fig3.tsv"
    conda:
        ENV
    shell:
        "python -m aptrack fig3 --scenario {input.scenario:q} --out {output.png:q}"
        " > {log:q} 2>&1"


# The report's heavy parts run as their own jobs, beside the others, so that the report job at
# the end only assembles: the servo's summary and figures, the identified (a, b), the timings.


rule servo:
    input:
        code("experiment.py", "loop.py", "loop_plots.py", "plots.py"),
    output:
        summary="data/closed/servo.json",
        diagram="figures/loop_diagram.png",
        diagram_svg="figures/loop_diagram.svg",
        response="figures/servo_response.png",
        response_svg="figures/servo_response.svg",
    params:
        cfg=sections("loop", "platforms", "frames", "scenario", "figures"),
    log:
        "logs/servo.log",
    benchmark:
        "logs/benchmarks/servo.tsv"
    conda:
        ENV
    shell:
        "python -m aptrack servo --diagram {output.diagram:q} --response {output.response:q}"
        " --out {output.summary:q} > {log:q} 2>&1"


rule identified:
    input:
        code("evaluate.py", "plots.py", "scenario.py", "trajectory.py"),
        track="data/tracks/rls_pf.npz",
        measurements="data/measurements.npz",
        scenario="data/scenario.csv",
    output:
        bias="data/identification_bias.json",
        figure="figures/identified_ab.png",
        svg="figures/identified_ab.svg",
    params:
        cfg=sections("frames", "scenario", "trackers", "figures"),
    log:
        "logs/identified.log",
    benchmark:
        "logs/benchmarks/identified.tsv"
    conda:
        ENV
    shell:
        "python -m aptrack identified --track {input.track:q}"
        " --measurements {input.measurements:q} --scenario {input.scenario:q}"
        " --figure {output.figure:q} --out {output.bias:q} > {log:q} 2>&1"


rule cost:
    input:
        code("speed.py", "baselines.py", "trackers"),
        trajectories=lambda w: expand(
            "data/trajectories/{name}/measurements.npz", name=TRAJECTORIES
        ),
    output:
        "report/cost.json",
    # Every core: the timings are taken with the machine to themselves (with another job
    # beside them they read 1.3-4 times higher); on a cluster the profile sets it back to 1.
    threads: ALL_CORES
    params:
        cfg=sections("variants", "trackers", "frames", "scenario", "trajectories", "cost"),
    log:
        "logs/cost.log",
    benchmark:
        "logs/benchmarks/cost.tsv"
    conda:
        ENV
    shell:
        "python -m aptrack cost --trajectories {input.trajectories:q} --out {output:q}"
        " > {log:q} 2>&1"


rule report:
    input:
        code("report.py", "notebooks/report.py"),
        notebook=str(BASE / "notebooks" / "report.py"),
        paper=str(BASE / "data" / "paper" / "tab1.csv"),
        scenario="data/scenario.csv",
        fig3="figures/fig3_trajectory.png",
        fig4="figures/fig4_tracking_error.png",
        tab1="data/tab1.csv",
        closed_indicators="data/closed/indicators.csv",
        closed_ratios="data/closed/ratios.csv",
        closed_choices="data/closed/metric_choices.csv",
        closed_fig4="figures/fig4_closed.png",
        servo=rules.servo.output,
        identified=rules.identified.output,
        cost="report/cost.json",
        airborne=lambda w: (
            [*AIRBORNE_FILES["indicators"], *AIRBORNE_FILES["ratios"],
             *AIRBORNE_FILES["rejection"], "figures/airborne_link.png", *HANDOVER]
            if AIRBORNE
            else []
        ),
        forests=expand("figures/forest_{kind}.png", kind=FORESTS),
        baseline_ratios="data/baselines/ratios.csv",
        baseline_sweep=lambda w: BASELINE_SWEEP,
        indicators="data/indicators.csv",
        ratios="data/ratios.csv",
        runs="data/indicators_runs.npz",
        measurements="data/measurements.npz",
        tracks=expand("data/tracks/{variant}.npz", variant=VARIANTS),
        real_motion=lambda w: REAL_MOTION,
        identification=lambda w: IDENTIFICATION,
    output:
        html=report("report/report.html", caption="captions/report.rst", category="Report"),
        ipynb="report/report.ipynb",
    params:
        cfg=aptrack_config.config_hash(CFG),
    log:
        "logs/report.log",
    benchmark:
        "logs/benchmarks/report.tsv"
    conda:
        ENV
    shell:
        "python -m aptrack report --notebook {input.notebook:q}"
        " --out {output.html:q} --ipynb {output.ipynb:q} > {log:q} 2>&1"


# ----------------------------------------------------------------------------- real motion
# Every trajectory of the config's `trajectories` section, open loop: sampled at the frame rate,
# measured by the paper's sensor on its own noise stream (seed and name), tracked by every
# `real_motion.variants` variant (but the `real_motion.untracked`), scored into its own Tab. 1
# and error figure; in the closed loop too (`real_motion.closed`, on the same noise), and for
# ADS-B the fit against the second interpolation (`real_motion.interpolation`). Each job's
# `cfg` param holds only its trajectory's entry and the sections it reads, so changing or
# adding a trajectory reruns its jobs (and the tables that gather them), never another's.

from aptrack import realmotion

TRAJECTORIES = list(CFG.get("trajectories") or {})
RM_VARIANTS = list(CFG["real_motion"]["variants"]) if TRAJECTORIES else []
# The trajectories the trackers run on (real_motion.untracked are only sampled and measured).
RM_TRACKED = realmotion.tracked(CFG)
# The closed loop's trajectories and trackers (real_motion.closed), and the ADS-B trajectories
# whose interpolation is compared with the second method (real_motion.interpolation).
RM_CLOSED = realmotion.closed_names(CFG)
RM_CLOSED_VARIANTS = realmotion.closed_variants(CFG) if RM_CLOSED else []
RM_INTERP = realmotion.interpolation_names(CFG)
RM_INTERP_VARIANTS = (
    list(CFG["real_motion"]["interpolation"]["variants"]) if RM_INTERP else []
)
# No trajectory: a pattern that matches no name, so the rules below never apply.
RM_NAME = "|".join(TRAJECTORIES) or "(?!)"
RM_TRACKED_NAME = "|".join(RM_TRACKED) or "(?!)"
RM_VARIANT = "|".join(RM_VARIANTS) or "(?!)"
RM_CLOSED_NAME = "|".join(RM_CLOSED) or "(?!)"
RM_CLOSED_VARIANT = "|".join(RM_CLOSED_VARIANTS) or "(?!)"
RM_INTERP_NAME = "|".join(RM_INTERP) or "(?!)"


def rm_sections(*keys, variant=None):
    return lambda w: realmotion.sections(CFG, w.name, *keys, variant=variant)


rule trajectory:
    input:
        code("realmotion.py", "trajectory.py", "scenario.py", "experiment.py", "evaluate.py"),
    output:
        "data/trajectories/{name}.npz",
    wildcard_constraints:
        name=RM_NAME,
    params:
        cfg=rm_sections(),
    log:
        "logs/trajectories/{name}.log",
    benchmark:
        "logs/benchmarks/trajectory_{name}.tsv"
    conda:
        ENV
    shell:
        "python -m aptrack trajectory --name {wildcards.name} --out {output:q} > {log:q} 2>&1"


rule trajectory_measure:
    input:
        code("realmotion.py", "trajectory.py", "experiment.py", "evaluate.py"),
        trajectory="data/trajectories/{name}.npz",
    output:
        "data/trajectories/{name}/measurements.npz",
    wildcard_constraints:
        name=RM_NAME,
    params:
        cfg=rm_sections("seed", "measurement.meas_std_mrad", "real_motion.runs"),
    log:
        "logs/trajectories/{name}_measure.log",
    benchmark:
        "logs/benchmarks/trajectory_measure_{name}.tsv"
    conda:
        ENV
    shell:
        "python -m aptrack trajectory-measure --name {wildcards.name}"
        " --trajectory {input.trajectory:q} --out {output:q} > {log:q} 2>&1"


rule trajectory_track:
    input:
        lambda w: code(
            "realmotion.py", "experiment.py", "trackers", "measure.py", "trajectory.py",
            kernel=kernel(w.variant),
        ),
        measurements="data/trajectories/{name}/measurements.npz",
    output:
        "data/trajectories/{name}/tracks/{variant}.npz",
    wildcard_constraints:
        name=RM_TRACKED_NAME,
        variant=RM_VARIANT,
    params:
        cfg=lambda w: realmotion.sections(CFG, w.name, "seed", "trackers", variant=w.variant),
    log:
        "logs/trajectories/{name}_track_{variant}.log",
    benchmark:
        "logs/benchmarks/trajectory_track_{name}_{variant}.tsv"
    conda:
        ENV
    shell:
        "python -m aptrack trajectory-track --name {wildcards.name} --variant {wildcards.variant}"
        " --measurements {input.measurements:q} --out {output:q} > {log:q} 2>&1"


rule trajectory_metrics:
    input:
        code("realmotion.py", "trajectory.py", "experiment.py", "evaluate.py", "metrics.py",
             "trackers"),
        trajectory="data/trajectories/{name}.npz",
        measurements="data/trajectories/{name}/measurements.npz",
        tracks=expand("data/trajectories/{{name}}/tracks/{variant}.npz", variant=RM_VARIANTS),
    output:
        indicators="data/trajectories/{name}_indicators.csv",
        ratios="data/trajectories/{name}_ratios.csv",
        diagnostics="data/trajectories/{name}_diagnostics.csv",
        bands="data/trajectories/{name}/bands.npz",
    wildcard_constraints:
        name=RM_TRACKED_NAME,
    params:
        cfg=lambda w: realmotion.sections(
            CFG, w.name, "seed", "metrics", "real_motion.variants", "trackers",
            *(f"variants.{v}" for v in RM_VARIANTS),
        ),
        tracks=lambda w, input: " ".join(
            f"{v}={p}" for v, p in zip(RM_VARIANTS, input.tracks, strict=True)
        ),
    log:
        "logs/trajectories/{name}_metrics.log",
    benchmark:
        "logs/benchmarks/trajectory_metrics_{name}.tsv"
    conda:
        ENV
    shell:
        "python -m aptrack trajectory-metrics --name {wildcards.name}"
        " --trajectory {input.trajectory:q} --measurements {input.measurements:q}"
        " --tracks {params.tracks} --indicators {output.indicators:q}"
        " --ratios {output.ratios:q} --diagnostics {output.diagnostics:q}"
        " --bands {output.bands:q} > {log:q} 2>&1"


# The closed pointing loop on a trajectory (aptrack.loop, as the `closed` rules run the paper's
# path): the camera's noise is the open loop's, run by run.
rule trajectory_closed:
    input:
        lambda w: code("realmotion.py", "experiment.py", "loop.py", "trackers",
                       kernel=kernel(w.variant)),
        measurements="data/trajectories/{name}/measurements.npz",
    output:
        "data/trajectories/{name}/closed/{variant}.npz",
    wildcard_constraints:
        name=RM_CLOSED_NAME,
        variant=RM_CLOSED_VARIANT,
    params:
        cfg=lambda w: realmotion.closed_sections(CFG, w.name, w.variant),
    log:
        "logs/trajectories/{name}_closed_{variant}.log",
    benchmark:
        "logs/benchmarks/trajectory_closed_{name}_{variant}.tsv"
    conda:
        ENV
    shell:
        "python -m aptrack trajectory-closed --name {wildcards.name} --variant {wildcards.variant}"
        " --measurements {input.measurements:q} --out {output:q} > {log:q} 2>&1"


rule trajectory_closed_metrics:
    input:
        code("realmotion.py", "trajectory.py", "experiment.py", "evaluate.py", "metrics.py",
             "trackers"),
        trajectory="data/trajectories/{name}.npz",
        measurements="data/trajectories/{name}/measurements.npz",
        tracks=expand("data/trajectories/{{name}}/closed/{variant}.npz",
                      variant=RM_CLOSED_VARIANTS),
    output:
        indicators="data/trajectories/closed/{name}_indicators.csv",
        ratios="data/trajectories/closed/{name}_ratios.csv",
        diagnostics="data/trajectories/closed/{name}_diagnostics.csv",
        bands="data/trajectories/{name}/closed_bands.npz",
    wildcard_constraints:
        name=RM_CLOSED_NAME,
    params:
        cfg=lambda w: realmotion.sections(
            CFG, w.name, "seed", "metrics", "real_motion.closed.variants", "trackers",
            *(f"variants.{v}" for v in RM_CLOSED_VARIANTS if v in CFG["variants"]),
        ),
        tracks=lambda w, input: " ".join(
            f"{v}={p}" for v, p in zip(RM_CLOSED_VARIANTS, input.tracks, strict=True)
        ),
    log:
        "logs/trajectories/{name}_closed_metrics.log",
    benchmark:
        "logs/benchmarks/trajectory_closed_metrics_{name}.tsv"
    conda:
        ENV
    shell:
        "python -m aptrack trajectory-metrics --closed --name {wildcards.name}"
        " --trajectory {input.trajectory:q} --measurements {input.measurements:q}"
        " --tracks {params.tracks} --indicators {output.indicators:q}"
        " --ratios {output.ratios:q} --diagnostics {output.diagnostics:q}"
        " --bands {output.bands:q} > {log:q} 2>&1"


# The ADS-B fit against the second method: the same fixes and window fitted by the other
# interpolation, the angles' difference, and the open-loop trackers rerun on it (same noise).
rule trajectory_interpolation:
    input:
        lambda w: code("realmotion.py", "trajectory.py", "experiment.py", "evaluate.py",
                       "metrics.py", "trackers", kernel=kernel(*RM_INTERP_VARIANTS)),
        trajectory="data/trajectories/{name}.npz",
        measurements="data/trajectories/{name}/measurements.npz",
        tracks=lambda w: [f"data/trajectories/{w.name}/tracks/{v}.npz" for v in RM_INTERP_VARIANTS],
    output:
        "data/trajectories/interpolation/{name}.csv",
    wildcard_constraints:
        name=RM_INTERP_NAME,
    params:
        cfg=lambda w: realmotion.sections(
            CFG, w.name, "seed", "metrics", "real_motion.interpolation", "trackers",
            *(f"variants.{v}" for v in RM_INTERP_VARIANTS),
        ),
        tracks=lambda w, input: " ".join(
            f"{v}={p}" for v, p in zip(RM_INTERP_VARIANTS, input.tracks, strict=True)
        ),
    log:
        "logs/trajectories/{name}_interpolation.log",
    benchmark:
        "logs/benchmarks/trajectory_interpolation_{name}.tsv"
    conda:
        ENV
    shell:
        "python -m aptrack trajectory-interpolation --name {wildcards.name}"
        " --trajectory {input.trajectory:q} --measurements {input.measurements:q}"
        " --tracks {params.tracks} --out {output:q} > {log:q} 2>&1"


rule trajectory_figure:
    input:
        code("realmotion.py", "plots_realmotion.py", "plots.py", "trajectory.py", "experiment.py",
             "evaluate.py"),
        trajectory="data/trajectories/{name}.npz",
        bands="data/trajectories/{name}/bands.npz",
        closed=lambda w: (
            [f"data/trajectories/{w.name}/closed_bands.npz"] if w.name in RM_CLOSED else []
        ),
    output:
        png="figures/trajectories/{name}_error.png",
        svg="figures/trajectories/{name}_error.svg",
    wildcard_constraints:
        name=RM_TRACKED_NAME,
    params:
        cfg=rm_sections("figures", "metrics.fov_mrad", "real_motion.variants"),
        closed=lambda w, input: f"--closed-bands {input.closed[0]}" if input.closed else "",
    log:
        "logs/trajectories/{name}_figure.log",
    benchmark:
        "logs/benchmarks/trajectory_figure_{name}.tsv"
    conda:
        ENV
    shell:
        "python -m aptrack trajectory-figure --name {wildcards.name}"
        " --trajectory {input.trajectory:q} --bands {input.bands:q} {params.closed}"
        " --out {output.png:q} > {log:q} 2>&1"


rule trajectories_collect:
    input:
        code("realmotion.py", "trajectory.py", "experiment.py", "evaluate.py"),
        trajectories=expand("data/trajectories/{name}.npz", name=TRAJECTORIES),
        indicators=expand("data/trajectories/{name}_indicators.csv", name=RM_TRACKED),
        ratios=expand("data/trajectories/{name}_ratios.csv", name=RM_TRACKED),
        diagnostics=expand("data/trajectories/{name}_diagnostics.csv", name=RM_TRACKED),
        closed_indicators=expand("data/trajectories/closed/{name}_indicators.csv", name=RM_CLOSED),
        closed_ratios=expand("data/trajectories/closed/{name}_ratios.csv", name=RM_CLOSED),
        closed_diagnostics=expand(
            "data/trajectories/closed/{name}_diagnostics.csv", name=RM_CLOSED
        ),
        interpolation=expand("data/trajectories/interpolation/{name}.csv", name=RM_INTERP),
    output:
        indicators="data/trajectories/indicators.csv",
        ratios="data/trajectories/ratios.csv",
        diagnostics="data/trajectories/diagnostics.csv",
        statistics="data/trajectories/statistics.csv",
        closed_indicators="data/trajectories/closed/indicators.csv",
        closed_ratios="data/trajectories/closed/ratios.csv",
        closed_diagnostics="data/trajectories/closed/diagnostics.csv",
        interpolation="data/trajectories/interpolation.csv",
    params:
        cfg=json.dumps(TRAJECTORIES),
        trajectories=lambda w, input: " ".join(
            f"{n}={p}" for n, p in zip(TRAJECTORIES, input.trajectories, strict=True)
        ),
    log:
        "logs/trajectories/collect.log",
    benchmark:
        "logs/benchmarks/trajectories_collect.tsv"
    conda:
        ENV
    shell:
        "python -m aptrack trajectories-collect --trajectories {params.trajectories}"
        " --indicators {input.indicators:q} --ratios {input.ratios:q}"
        " --diagnostics {input.diagnostics:q} --indicators-out {output.indicators:q}"
        " --ratios-out {output.ratios:q} --diagnostics-out {output.diagnostics:q}"
        " --statistics-out {output.statistics:q}"
        " --closed-indicators {input.closed_indicators:q} --closed-ratios {input.closed_ratios:q}"
        " --closed-diagnostics {input.closed_diagnostics:q}"
        " --interpolation {input.interpolation:q}"
        " --closed-indicators-out {output.closed_indicators:q}"
        " --closed-ratios-out {output.closed_ratios:q}"
        " --closed-diagnostics-out {output.closed_diagnostics:q}"
        " --interpolation-out {output.interpolation:q} > {log:q} 2>&1"


# The report's real-motion inputs (its input list names this).
REAL_MOTION = (
    [
        "data/trajectories/indicators.csv",
        "data/trajectories/ratios.csv",
        "data/trajectories/diagnostics.csv",
        "data/trajectories/statistics.csv",
        "data/trajectories/closed/indicators.csv",
        "data/trajectories/interpolation.csv",
        *expand("data/trajectories/{name}.npz", name=TRAJECTORIES),
        *expand("data/trajectories/{name}/measurements.npz", name=TRAJECTORIES),
        *expand("figures/trajectories/{name}_error.png", name=RM_TRACKED),
    ]
    if TRAJECTORIES
    else []
)


# ----------------------------------------------------------------------------- identification
# The identification study (aptrack.idstudy): the bias on a positive control, the unbiased
# variants and the paths where the model matters, with their Tab. 1 and figure, in one job (the
# default's time budget; config/large.yaml's full study is the same job, larger).
IDENTIFICATION = (
    ["data/identification/tab1.csv", "figures/identification.png"]
    if "identification" in CFG
    else []
)


rule identification:
    input:
        code("idstudy.py", "plots_identification.py", "trackers"),
    output:
        bias="data/identification/bias.csv",
        joins="data/identification/joins.csv",
        tab1="data/identification/tab1.csv",
        ratios="data/identification/ratios.csv",
        params="data/identification/params.csv",
        strides="data/identification/strides.csv",
        series="data/identification/series.npz",
        figure="figures/identification.png",
        svg="figures/identification.svg",
    params:
        cfg=sections("identification", "trackers", "variants", "measurement", "metrics",
                     "frames", "scenario", "seed", "figures", "loop", "platforms"),
    log:
        "logs/identification.log",
    benchmark:
        "logs/benchmarks/identification.tsv"
    conda:
        ENV
    shell:
        "python -m aptrack identification --out data/identification --figure {output.figure:q}"
        " > {log:q} 2>&1"
