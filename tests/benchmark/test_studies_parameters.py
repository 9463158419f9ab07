"""Study parameters: value lists on the command line (ranges, lists, single values), their checks,
and the sweep grid."""
import argparse

import pytest

from benchmark.studies import cli
from benchmark.studies.parameters import PARAMETERS, StudySetting, grid, parse_param, parse_params


def test_range_with_step_includes_both_ends():
    parameter, values = parse_param("band=470..1700:10")
    assert parameter.field == "band_nm"
    assert len(values) == 124
    assert values[0] == 470 and values[-1] == 1700
    assert all(abs((b - a) - 10) < 1e-9 for a, b in zip(values, values[1:]))


def test_range_stops_at_the_last_step_below_the_end():
    assert parse_param("band=470..1700:20")[1][-1] == 1690
    assert parse_param("led_angle=0..90:22.5")[1] == (0.0, 22.5, 45.0, 67.5, 90.0)


def test_list_single_value_and_roman_skin_types():
    assert parse_param("led_angle=0,45,90")[1] == (0.0, 45.0, 90.0)
    assert parse_param("depth=2")[1] == (2.0,)
    assert parse_param("fitzpatrick=II,VI")[1] == (2.0, 6.0)
    assert parse_param("band_nm=940")[0] is PARAMETERS["band"]  # the field name is accepted too


@pytest.mark.parametrize("text, words", [
    ("band=470..2000:10", ["band", "2000", "[470, 1700] nm"]),
    ("band=400", ["band", "400", "[470, 1700] nm"]),
    ("band=470..1700", ["band", "needs a step"]),
    ("band=1700..470:10", ["band", "upwards"]),
    ("band=470..1700:0", ["band", "step", "> 0"]),
    ("band=470..1700:-10", ["band", "step", "> 0"]),
    ("band=470..1700:0.001", ["band", "at most 2000"]),
    ("led_angle=0,,90", ["led_angle", "empty value"]),
    ("led_angle=0,45,45", ["led_angle", "repeat"]),
    ("led_angle=180", ["led_angle", "[0, 180) deg"]),
    ("led_angle=abc", ["led_angle", "'abc' is not a number"]),
    ("fitzpatrick=2.5", ["fitzpatrick", "integer"]),
    ("fitzpatrick=7", ["fitzpatrick", "[1, 6]"]),
    ("colour=3", ["unknown parameter 'colour'", "band (", "led_angle ("]),
    ("band", ["NAME=VALUES"]),
    ("band=", ["NAME=VALUES"]),
])
def test_bad_values_are_rejected_with_the_parameter_and_its_range(text, words):
    with pytest.raises(ValueError) as err:
        parse_param(text)
    for word in words:
        assert word in str(err.value), str(err.value)


def test_a_parameter_may_be_given_once():
    with pytest.raises(ValueError, match="band is given twice"):
        parse_params(["band=470", "band_nm=940"])


def test_grid_is_the_full_product_with_the_first_parameter_fastest():
    settings = grid(parse_params(["band=470,940,1300", "fitzpatrick=2,6"]))
    assert [(s.band_nm, s.fitzpatrick) for s in settings] == [
        (470, 2), (940, 2), (1300, 2), (470, 6), (940, 6), (1300, 6)]
    assert all(s.depth_mm == StudySetting().depth_mm for s in settings)


def test_setting_checks_every_field():
    with pytest.raises(ValueError, match=r"bmi: 5 is outside the allowed range \[10, 80\] kg/m\^2"):
        StudySetting(bmi=5)


def _parser():
    parser = argparse.ArgumentParser(prog="veinbench")
    cli.register(parser.add_subparsers(dest="command"))
    return parser


def test_cli_parses_sweep_and_taguchi_options(tmp_path):
    args = _parser().parse_args(["study", "sweep", "--param", "band=470..1700:10", "--param", "led_angle=0,45,90",
                                 "--exposure", "0.002", "--out", str(tmp_path)])
    assert args.param == ["band=470..1700:10", "led_angle=0,45,90"] and args.exposure == 0.002
    assert parse_params(args.param)["led_angle_deg"] == (0.0, 45.0, 90.0)
    args = _parser().parse_args(["study", "taguchi", "--design", "L16", "--analysis", "ic:larger", "--out", "x"])
    assert args.design == "L16" and args.analysis == ["ic:larger"]


def test_cli_rejects_a_bad_range_before_rendering(tmp_path):
    args = _parser().parse_args(["study", "sweep", "--param", "band=470..2000:10", "--out", str(tmp_path)])
    with pytest.raises(ValueError, match=r"band: 2000 is outside the allowed range \[470, 1700\] nm"):
        args.func(args)
    assert not any(tmp_path.iterdir())


def test_cli_rejects_a_bad_analysis(tmp_path):
    args = _parser().parse_args(["study", "taguchi", "--analysis", "ic:biggest", "--out", str(tmp_path)])
    with pytest.raises(ValueError, match="RESPONSE:KIND"):
        args.func(args)
