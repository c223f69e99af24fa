"""Campaigns: many runs of one config with varied parameters (``uvms-pin sweep``).

A campaign file names a base config, the parameters to vary and how (uniform, log-uniform
and normal draws, relative errors, horizontal vectors, grids; random or Latin hypercube
sampling), the number of samples and a seed, and success criteria on the run metrics.
Runs execute serially, on local processes or on a Dask cluster, each saved as it
finishes; the table (CSV, Parquet) and the report do not depend on the executor.

>>> from uvms_pin.campaign import run_campaign
>>> outcome = run_campaign("configs/campaigns/scheme2_robustness.yaml")  # doctest: +SKIP
"""

from __future__ import annotations

from .criteria import Criterion
from .executors import DaskExecutor, ProcessExecutor, SerialExecutor, run_task
from .plan import Plan, PlannedRun, make_plan
from .run import CampaignOutcome, run_campaign, run_file
from .spec import CampaignSpec, ParameterSpec, campaign_from_dict, load_campaign
from .sweep_command import add_sweep_command, main
from .table import flatten_metrics, read_csv

__all__ = [
    "CampaignOutcome", "CampaignSpec", "Criterion", "DaskExecutor", "ParameterSpec", "Plan",
    "PlannedRun", "ProcessExecutor", "SerialExecutor", "add_sweep_command",
    "campaign_from_dict", "flatten_metrics", "load_campaign", "main", "make_plan",
    "read_csv", "run_campaign", "run_file", "run_task",
]
