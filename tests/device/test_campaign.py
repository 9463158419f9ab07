"""Fault campaign: 200 procedures with random faults never insert during a safety condition, always
end in a defined state, and report every fault."""
from device.campaign import run_campaign

RUNS = 200


def test_fault_campaign(config, cache):
    summary = run_campaign(config, runs=RUNS, faults_per_run=2, seed=2026, window_s=(0.0, 8.0), cache=cache)
    assert len(summary["runs"]) == RUNS
    assert summary["insertions_during_hazard"] == 0, [r for r in summary["runs"] if r["insertions_during_hazard"]]
    assert summary["undefined_end_states"] == 0, [r for r in summary["runs"] if not r["defined_end_state"]]
    assert summary["faults_missing_from_report"] == 0
    # faults really struck and were really seen: the campaign is not vacuous
    assert summary["faults_struck"] >= 0.6 * summary["faults_injected"]
    assert summary["outcomes"].get("aborted", 0) >= 0.3 * RUNS
    # every success under faults still put the tip in the vein
    successes = [r for r in summary["runs"] if r["outcome"] == "success"]
    assert successes and all(r["tip_in_vein"] for r in successes)
