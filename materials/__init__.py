"""Tissue optics for veinbench: chromophore spectra, tissue compositions → μa, μs, g, n (470–1700 nm).

`from materials import Tissue, tissue, optical_properties`; demographics in `materials.demographics`.
"""
from materials import demographics
from materials.optics import OpticalProperties, optical_properties
from materials.tissue import TISSUE_NAMES, Tissue, tissue

__all__ = ["OpticalProperties", "demographics", "TISSUE_NAMES", "Tissue", "optical_properties", "tissue"]
