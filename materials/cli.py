"""`veinbench materials`: print a tissue's optical properties over a wavelength range and plot them."""
from __future__ import annotations

import argparse
import dataclasses
import os
from pathlib import Path

import numpy as np

from materials import spectra
from materials.optics import OpticalProperties, optical_properties
from materials.tissue import TISSUE_NAMES, Tissue, tissue

PLOT_FORMATS = (".png", ".pdf", ".svg")


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the `materials` subcommand."""
    parser = subparsers.add_parser(
        "materials", help="print and plot a tissue's optical properties (mua, mus, g, n)",
        description="Tabulate a default tissue's optical properties and optionally plot the spectra.")
    parser.add_argument("--tissue", choices=TISSUE_NAMES, default="dermis")
    parser.add_argument("--from", dest="start_nm", type=float, default=470.0, help="first wavelength, nm")
    parser.add_argument("--to", dest="stop_nm", type=float, default=1700.0, help="last wavelength, nm")
    parser.add_argument("--step", dest="step_nm", type=float, default=10.0, help="wavelength step, nm")
    parser.add_argument("--plot", type=Path, help="save the spectra figure here (.png, .pdf or .svg)")
    parser.add_argument("--allow-extrapolation", action="store_true",
                        help="accept 250-2000 nm instead of 470-1700 nm")
    parser.set_defaults(func=run)


def wavelength_grid(start_nm: float, stop_nm: float, step_nm: float) -> np.ndarray:
    """start, start + step, ... up to and including stop (within 1e-9 of a step), in nm."""
    if not step_nm > 0:
        raise ValueError(f"--step must be > 0 nm, got {step_nm:g}")
    if not stop_nm >= start_nm:
        raise ValueError(f"--to must be >= --from ({start_nm:g} nm), got {stop_nm:g}")
    count = int(np.floor((stop_nm - start_nm) / step_nm + 1e-9)) + 1
    return start_nm + step_nm * np.arange(count)


def format_table(sample: Tissue, wavelength_nm: np.ndarray, props: OpticalProperties) -> str:
    """A plain-text table, one row per wavelength, with the composition as '#' header lines."""
    fields = ", ".join(f"{f.name}={getattr(sample, f.name)}" for f in dataclasses.fields(sample))
    lines = [f"# {fields}",
             f"# {'wavelength_nm':>13} {'mua_mm':>11} {'mus_mm':>11} {'musp_mm':>11} {'g':>7} {'n':>7}"]
    for lam, mua, mus, musp, g, n in zip(wavelength_nm, props.mua_mm, props.mus_mm, props.musp_mm,
                                         props.g, props.n):
        lines.append(f"  {lam:13.2f} {mua:11.5g} {mus:11.5g} {musp:11.5g} {g:7.4f} {n:7.4f}")
    return "\n".join(lines)


def plot_spectra(sample: Tissue, wavelength_nm: np.ndarray, props: OpticalProperties, path: Path,
                 allow_extrapolation: bool = False) -> None:
    """Save μa of each chromophore and of the tissue, and μs′, μs, on log axes (written atomically)."""
    from matplotlib.figure import Figure

    path = Path(path)
    if path.suffix.lower() not in PLOT_FORMATS:
        raise ValueError(f"--plot must end in one of {PLOT_FORMATS}, got {path.name!r}")
    lam, extra = wavelength_nm, allow_extrapolation
    chromophores = {
        "whole blood, SO2 100 %": spectra.blood_mua_mm(lam, 1.0, extra),
        "whole blood, SO2 0 %": spectra.blood_mua_mm(lam, 0.0, extra),
        "water": spectra.water_mua_mm(lam, extra),
        "lipid": spectra.lipid_mua_mm(lam, extra),
        "eumelanosome": spectra.eumelanosome_mua_mm(lam, extra),
        "pheomelanosome": spectra.pheomelanosome_mua_mm(lam, extra),
    }
    fig = Figure(figsize=(8, 8), layout="constrained")
    top, bottom = fig.subplots(2, 1, sharex=True)
    for label, mua in chromophores.items():
        top.plot(lam, mua, lw=1, label=label)
    top.plot(lam, props.mua_mm, color="black", lw=2.5, label=f"{sample.name} (tissue)")
    top.set(yscale="log", ylabel="absorption coefficient μa (mm⁻¹)",
            title=f"{sample.name}: B={sample.blood_fraction:g}, S={sample.saturation:g}, "
                  f"W={sample.water_fraction:g}, F={sample.fat_fraction:g}, M={sample.melanin_fraction:g}")
    top.legend(fontsize="small", ncols=2)
    bottom.plot(lam, props.musp_mm, color="black", lw=2.5, label="μs′ = μs (1 − g)")
    bottom.plot(lam, props.mus_mm, color="tab:gray", lw=1.5, label="μs")
    bottom.set(yscale="log", xlabel="wavelength (nm)", ylabel="scattering coefficient (mm⁻¹)")
    bottom.legend(fontsize="small")
    for axis in (top, bottom):
        axis.grid(True, which="both", alpha=0.3)
    tmp = path.with_name(path.name + ".tmp")
    fig.savefig(tmp, format=path.suffix.lower().lstrip("."), dpi=120)
    os.replace(tmp, path)


def run(args: argparse.Namespace) -> int:
    """Print the table and, with --plot, save the figure."""
    sample = tissue(args.tissue)
    wavelength = wavelength_grid(args.start_nm, args.stop_nm, args.step_nm)
    props = optical_properties(sample, wavelength, allow_extrapolation=args.allow_extrapolation)
    print(format_table(sample, wavelength, props))
    if args.plot is not None:
        plot_spectra(sample, wavelength, props, args.plot, args.allow_extrapolation)
        print(f"# plot written to {args.plot}")
    return 0
