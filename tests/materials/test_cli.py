"""`veinbench materials`: the printed table carries optical_properties' numbers; the plot is written."""
from __future__ import annotations

import argparse

import numpy as np
import pytest
from matplotlib.image import imread

from materials import cli, optical_properties, tissue


def run(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="veinbench")
    cli.register(parser.add_subparsers(dest="command"))
    args = parser.parse_args(argv)
    return args.func(args)


def test_table_and_plot_for_dermis(tmp_path, capsys):
    plot = tmp_path / "dermis.png"
    assert run(["materials", "--tissue", "dermis", "--from", "470", "--to", "1700", "--step", "10",
                "--plot", str(plot)]) == 0
    rows = [line.split() for line in capsys.readouterr().out.splitlines() if not line.startswith("#")]
    table = np.array(rows, dtype=float)
    assert table.shape == (124, 6)
    assert table[:, 0] == pytest.approx(np.arange(470.0, 1701.0, 10.0))
    props = optical_properties(tissue("dermis"), table[:, 0])
    for column, values in enumerate((props.mua_mm, props.mus_mm, props.musp_mm, props.g, props.n), 1):
        assert table[:, column] == pytest.approx(values, rel=1e-3)
    image = imread(plot)
    assert image.shape[0] > 500 and image.shape[1] > 500 and image[..., :3].std() > 0.05
    assert list(tmp_path.iterdir()) == [plot]


def test_out_of_range_wavelengths_and_bad_plot_name_raise(tmp_path):
    with pytest.raises(ValueError, match="wavelength_nm must be within 470-1700 nm"):
        run(["materials", "--from", "1600", "--to", "2000"])
    with pytest.raises(ValueError, match=r"--step must be > 0 nm"):
        run(["materials", "--step", "0"])
    with pytest.raises(ValueError, match=r"--plot must end in one of"):
        run(["materials", "--from", "800", "--to", "810", "--plot", str(tmp_path / "plot.txt")])


def test_extrapolation_flag_widens_the_range(capsys):
    assert run(["materials", "--tissue", "venous_blood", "--from", "1800", "--to", "2000", "--step", "100",
                "--allow-extrapolation"]) == 0
    assert len([l for l in capsys.readouterr().out.splitlines() if not l.startswith("#")]) == 3
