"""Campaigns at scale: missions × a grid of options × seeds, run in batches on the local machine or a
Ray cluster, resumably, into one Parquet table (``topotrack sweep``)."""

from .campaign import AXES, Campaign, CampaignError, Mission, load_campaign, parse_campaign
from .sweep import run_sweep, summary_groups

__all__ = [
    "AXES",
    "Campaign",
    "CampaignError",
    "Mission",
    "load_campaign",
    "parse_campaign",
    "run_sweep",
    "summary_groups",
]
