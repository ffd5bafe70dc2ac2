"""A seeded sample of the hostile-input campaign (``scripts/hostile_campaign.py``): every case is clean.

Clean means a result of finite numbers or a ``JumpbotError`` (on the command line: exit 0, 1 or 2 with one
line), never a raw exception, a NaN from finite input, a hang or a crash. The whole campaign is the script's.
"""

from __future__ import annotations

import importlib
import sys
from pathlib import Path

import pytest

SCRIPTS = Path(__file__).resolve().parents[1] / "scripts"


def _campaign():
    if str(SCRIPTS) not in sys.path:  # (the workers are spawned: they import the script by its name)
        sys.path.insert(0, str(SCRIPTS))
    return importlib.import_module("hostile_campaign")


@pytest.mark.slow
def test_a_seeded_sample_of_the_campaign_is_clean():
    campaign = _campaign()
    counts, failures = campaign.run_campaign(quick=True, seed=7, per_surface=40, limit=120.0)
    assert set(counts) == set(campaign.SURFACES)
    assert sum(sum(c.values()) for c in counts.values()) == 40 * len(campaign.SURFACES)
    assert failures == []


def test_the_campaign_classifies_a_raw_exception_and_a_nan():
    campaign = _campaign()
    assert campaign._finite([1.0, (2.0, 3.0)]) and not campaign._finite([1.0, float("nan")])
    outcome, detail = campaign._run("target", {"no_such_field": 1.0}, Path("."))
    assert outcome == "traceback" and detail.startswith("TypeError")
