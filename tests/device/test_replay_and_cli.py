"""Swapping the simulated cameras for a recording by configuration alone, and the command line."""
import json

from benchmark.cli import main
from device.config import load_config
from device.run import run_procedure

REQUIRED = ("outcome", "tip_to_vein_axis_mm", "time_to_completion_s", "faults")


def test_replayed_recording_gives_the_same_procedure(config, cache, tmp_path):
    recording = tmp_path / "recording"
    live = run_procedure(config, 5, cache=cache, record_dir=recording)
    replay_config = load_config("chen2013-forearm-acf", {"stereo": {"backend": "replay", "dataset": str(recording)}})
    replayed = run_procedure(replay_config, 5, cache=cache)
    assert replayed["backends"]["stereo"] == "replay" and live["backends"]["stereo"] == "mock"
    assert replayed["outcome"] == live["outcome"] == "success"
    assert replayed["events"] == live["events"]
    assert replayed["tip_to_vein_axis_mm"] == live["tip_to_vein_axis_mm"]


def test_cli_run_writes_the_report_and_annotated_frames(tmp_path, capsys):
    out = tmp_path / "run"
    code = main(["device", "run", "chen2013-forearm-acf", "--seed", "2", "--out", str(out),
                 "--fault", "frame_drop:at_s=4.2,frames=1"])
    assert code == 0
    report = json.loads((out / "report.json").read_text())
    assert all(key in report for key in REQUIRED)
    assert report["outcome"] == "success" and report["tip_to_vein_axis_mm"] < 0.5
    fault = report["faults"][0]
    assert fault["fault"]["kind"] == "frame_drop" and fault["struck_s"] == 4.2 and fault["reaction"]
    assert len(report["frames"]) >= 3 and all((out / name).is_file() for name in report["frames"])
    assert json.loads(capsys.readouterr().out)["outcome"] == "success"


def test_cli_bad_fault_is_one_clear_error(capsys):
    assert main(["device", "run", "chen2013-forearm-acf", "--fault", "encoder_slip:at_s=1,axis=q,amount=1"]) == 2
    assert "axis" in capsys.readouterr().err
