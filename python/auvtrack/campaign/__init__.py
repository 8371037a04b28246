"""Campaigns: Monte Carlo studies and parameter sweeps of a scenario (docs/campaigns.md).

:class:`Campaign` (a base :class:`~auvtrack.Scenario`, the varied fields, the sample count
and the seed), :meth:`Campaign.run` (serial, threads, processes or Dask) returning a
:class:`CampaignResult` (a pandas table of one row per run, optional trajectories as an
xarray Dataset, plots), :meth:`Campaign.load` (a stored campaign, finished or partial).
Distributions: :mod:`auvtrack.dist`.
"""

from ._campaign import EXECUTORS, STATUSES, TRAJECTORY_SIGNALS, Campaign, CampaignResult

__all__ = ["Campaign", "CampaignResult", "STATUSES", "EXECUTORS", "TRAJECTORY_SIGNALS"]
