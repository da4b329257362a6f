# ---
# jupyter:
#   jupytext:
#     formats: ipynb,py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
#   kernelspec:
#     display_name: aptrack (.venv)
#     language: python
#     name: aptrack
# ---

# %% [markdown]
# # Replicating Cao & Guo (2015): adaptive parameter identification tracking with a particle filter
#
# Cao Yang and Guo Jing, "Adaptive parameter identification tracking based on particle filter for
# airborne laser communication", *Infrared and Laser Engineering* 44(10), 2015, 3098-3102.
#
# **What is replicated.** The paper models the angle of an airborne laser-communication partner
# with a third-order motion model, x''' = a x'' + b + n(t) (eq. 2), identifies (a, b) online by
# least squares with exponential forgetting (eq. 5-10), tracks the angle with a particle filter
# whose transition those (a, b) set (eq. 11-13), and claims in Tab. 1 to beat a Kalman filter on
# four indicators in a 3 mrad field of view. The experiment (Sec. 3) is a laser spot driven along a
# five-segment path on a wall and seen by the tracking system through eq. (15). This report
# regenerates that experiment from `config/config.yaml`; every choice the paper leaves open is in
# the table below with its reason.

# %%
from IPython.display import Image, display

from aptrack import config, report, scenario

CONFIG_PATH = report.config_path()
cfg = config.load(CONFIG_PATH)
scn = scenario.load("data/scenario.csv", cfg["scenario"])

# %% [markdown]
# ## The experiment (Sec. 3, Fig. 3)

# %%
durations = [s["duration_s"] for s in cfg["scenario"]["segments"]]
display(
    report.table(
        [
            {
                "segment": i + 1,
                "motion": label,
                "start / s": f"{start:g}",
                "duration / s": f"{dur:g}",
            }
            for i, (label, start, dur) in enumerate(
                zip(scn.labels, scn.segment_starts, durations, strict=True)
            )
        ],
        ["segment", "motion", "start / s", "duration / s"],
        caption=f"The maneuver: {len(durations)} segments, {sum(durations):g} s in all, "
        f"sampled every {cfg['scenario']['h']:g} s ({scn.t.size} samples)",
    )
)
display(Image(filename="figures/fig3_trajectory.png"))

# %% [markdown]
# **Fig. 3.** The spot's path on the wall (left; numbers give the segment order, the circle marks
# the start and the square the end) and the azimuth and elevation ("pitch" in the paper) that the
# tracking system sees through eq. (15) (right; dotted lines mark the segment joins).

# %% [markdown]
# ## Tab. 1 as printed

# %%
display(
    report.table(
        report.paper_tab1(),
        {
            "label": "indicator",
            "unit": "unit",
            "rls_pf": "parameter identification with PF",
            "kalman": "Kalman",
        },
        caption="Tab. 1 of the paper (3 mrad fine-tracking field of view), data/paper/tab1.csv",
    )
)

# %% [markdown]
# ## Open choices
# Every value the paper does not give, as run, with the reason recorded beside it in the config.

# %%
display(
    report.table(
        config.open_choices(cfg, CONFIG_PATH),
        {"key": "key", "value": "value", "reason": "reason"},
        caption=f"Open choices ({CONFIG_PATH.name})",
    )
)

# %% [markdown]
# ## Provenance

# %%
display(report.table(report.provenance(cfg, CONFIG_PATH), ["item", "value"]))
