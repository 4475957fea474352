"""Campaigns at scale: Monte Carlo and gain-grid studies, local or on dask.distributed.

A campaign file names a base design, the design keys to vary over a grid, the random factors
drawn per sample, and the metrics with their limits (schema :mod:`~pidob_design.campaign.spec`,
read by :mod:`~pidob_design.campaign.loader`). It is cut into chunks of samples of one grid
cell (:mod:`~pidob_design.campaign.runner`), run by an executor
(:mod:`~pidob_design.campaign.executors`), stored chunk by chunk as Parquet
(:mod:`~pidob_design.campaign.store`), aggregated per cell
(:mod:`~pidob_design.campaign.aggregate`) and reported (:mod:`~pidob_design.campaign.report`).

Examples
--------
>>> from pidob_design.campaign import load_campaign, run_campaign
>>> spec = load_campaign("analysis/campaigns/robustness.toml")  # doctest: +SKIP
>>> result = run_campaign(spec, "reports/campaigns/robustness")  # doctest: +SKIP
"""

from pidob_design.campaign.aggregate import CampaignResult, MetricSummary, RunStatistics
from pidob_design.campaign.executors import (
    EXECUTOR_NAMES,
    DaskExecutor,
    LocalExecutor,
    ProcessExecutor,
    make_executor,
)
from pidob_design.campaign.loader import load_campaign
from pidob_design.campaign.runner import CampaignPlan, plan_campaign, run_campaign
from pidob_design.campaign.spec import CampaignSpec

__all__ = [
    "EXECUTOR_NAMES",
    "CampaignPlan",
    "CampaignResult",
    "CampaignSpec",
    "DaskExecutor",
    "LocalExecutor",
    "MetricSummary",
    "ProcessExecutor",
    "RunStatistics",
    "load_campaign",
    "make_executor",
    "plan_campaign",
    "run_campaign",
]
