"""One rule per mission option: the command line, the web API, campaign files and MissionOptions itself
refuse the same values with the same words (missions.options.option_problem)."""

import math

import pytest

from topotrack.campaigns import CampaignError, parse_campaign
from topotrack.missions import MissionOptions
from topotrack.missions.options import option_problem
from topotrack.web.api import MapRegistry, handle

from _cli import run_cli

# (option, bad value, how the command line spells it, the rule's words)
BAD = [
    ("k_r", 0.0, ["--kr", "0"], "expected a number in (0, 100]"),
    ("k_r", -1.0, ["--kr", "-1"], "expected a number in (0, 100]"),
    ("k_r", 101.0, ["--kr", "101"], "expected a number in (0, 100]"),
    ("k_r", math.nan, ["--kr", "nan"], "expected a finite number"),
    ("faults", "medium", ["--faults", "medium"], "expected one of none, light, severe"),
    ("weights", [1.5, 0.0], ["--weights", "1.5,0"], "P_goal and P_line must each be 0 or from 0.001 to 1"),
    ("weights", [0.0, 0.0], ["--weights", "0,0"], "and not both 0"),
]


def _mission_kwargs(option, value):
    from topotrack.execution.weights import SchemaWeights

    if option == "weights":
        return {"weights": SchemaWeights.free_path(*value)}
    return {option: value}


@pytest.mark.parametrize("option, value, flag, words", BAD)
def test_every_door_refuses_the_same_values_with_the_same_words(option, value, flag, words):
    assert words in option_problem(option, value)
    with pytest.raises(ValueError) as err:  # the library
        MissionOptions(**_mission_kwargs(option, value))
    assert words in str(err.value) and option in str(err.value)
    p = run_cli("run", "factory", "B", "K", *flag, timeout=120)
    assert p.returncode == 2 and words in " ".join(p.stderr.split()) and "Traceback" not in p.stderr  # the CLI
    status, answer = handle(
        MapRegistry(), "POST", "/api/run", {}, {"map": "factory", "start": "B", "goal": "K", option: value}
    )
    assert status == 400 and words in answer["error"] and answer["error"].startswith(option)  # the web API
    grid = {option: [value]}
    with pytest.raises(CampaignError) as err:  # a campaign file
        parse_campaign({"seeds": 1, "missions": [{"map": "factory", "start": "B", "goal": "K"}], "grid": grid})
    assert f"grid.{option}[1]: " in str(err.value) and words in str(err.value)


@pytest.mark.parametrize("option, value", [("k_r", 10.0), ("k_r", 100), ("faults", "severe"), ("weights", [0.0, 1.0])])
def test_every_door_takes_the_same_good_values(option, value):
    assert option_problem(option, value) is None
    MissionOptions(**_mission_kwargs(option, value))
    parse_campaign({"seeds": 1, "missions": [{"map": "factory", "start": "B", "goal": "K"}], "grid": {option: [value]}})
