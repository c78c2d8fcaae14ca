"""The closed-loop contract's loader (truckroll.contract): what it builds from contract/closed_loop.json
and the errors it gives for a missing or malformed file (no FMUs needed)."""

from __future__ import annotations

import json

import pytest

from truckroll import contract, cosim, metrics, scenarios
from truckroll.contract import CONTRACT, ContractError


def test_the_package_is_built_on_the_contract():
    c = CONTRACT.coupling
    assert cosim.PLANT_TO_CTRL == c.plant_to_controller and cosim.CTRL_TO_PLANT == c.controller_to_plant
    assert cosim.COMMUNICATION_STEP == c.communication_step_s
    assert set(cosim.ROAD_RELATIVE_SENSORS.values()) <= set(cosim.PLANT_TO_CTRL.values())
    assert metrics.LTR_BAND == CONTRACT.metrics.ltr_band
    assert list(scenarios.SCENARIOS) == ["S1", "S2", "S3"]
    s3 = scenarios.SCENARIOS["S3"]
    assert s3.lane_change_end == 5.5 and s3.y_ref(3.0) == 5.0 and s3.actuation == 2
    # the paper rows: the contract's paper configuration on top of the row's own settings
    for row in ("LQC_paper", "MPC_paper"):
        params = scenarios.CONTROLLER_BY_NAME[row].params
        assert {k: params[k] for k in CONTRACT.paper_controller} == CONTRACT.paper_controller
    assert CONTRACT.paper_controller["mpc_slack_per_point"] is False and CONTRACT.paper_controller["Hc"] == 9


def test_types_follow_the_number_syntax():
    """A number with a decimal point is an FMI Real (float), one without an Integer (int)."""
    s1 = scenarios.SCENARIOS["S1"].plant_params
    assert type(s1["wind_profile"]) is int and type(s1["wind_t0"]) is float and type(s1["seed"]) is int


def test_road_relative_sensors_for_the_papers_observer():
    assert cosim.plant_to_ctrl_for({"obs_model": 2}) == cosim.PLANT_TO_CTRL
    paper = cosim.plant_to_ctrl_for({"obs_model": 0})
    assert paper["roll_rate_rel_meas"] == "roll_rate_meas" and "roll_rate_meas" not in paper


def test_a_missing_file_is_a_clear_error(tmp_path):
    with pytest.raises(ContractError, match="cannot be read"):
        contract.load(tmp_path / "closed_loop.json")


def test_a_malformed_file_is_a_clear_error(tmp_path):
    bad = tmp_path / "closed_loop.json"
    bad.write_text("{")
    with pytest.raises(ContractError, match="not valid JSON"):
        contract.load(bad)
    data = json.loads(contract.CONTRACT_PATH.read_text())
    del data["scenarios"]["S2"]["plant"]
    bad.write_text(json.dumps(data))
    with pytest.raises(ContractError, match=r"scenarios\.S2 has no 'plant'"):
        contract.load(bad)
    data = json.loads(contract.CONTRACT_PATH.read_text())
    data["scenarios"]["S3"]["y_ref"] = {"kind": "step"}
    bad.write_text(json.dumps(data))
    with pytest.raises(ContractError, match="y_ref.kind 'step'"):
        contract.load(bad)
