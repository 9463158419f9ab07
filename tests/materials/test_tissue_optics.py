"""Default tissues and `optical_properties` against Jacques 2013, Salomatina 2006 (measured layers),
Ding 2006 / Matiatou 2021 refractive indices and Bosschaart 2014 blood scattering."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from materials import TISSUE_NAMES, Tissue, optical_properties, spectra, tissue
from materials.tables import spectrum

#: Wavelengths inside Jacques' 400–1300 nm fit range, and one beyond it (extrapolated).
SALOMATINA_NM = (500.0, 700.0, 900.0, 1100.0, 1300.0)
SALOMATINA_EXTRAPOLATED_NM = 1600.0


def salomatina(layer: str, column: str, wavelength_nm: float) -> tuple[float, float]:
    """(value, SD) of a Salomatina 2006 layer at a wavelength (mm⁻¹)."""
    where = ("layer", layer)
    x, value = spectrum("skin_layers_salomatina2006", column, where=where)
    _, sd = spectrum("skin_layers_salomatina2006", column.replace("_mm-1", "_sd_mm-1"), where=where)
    return float(np.interp(wavelength_nm, x, value)), float(np.interp(wavelength_nm, x, sd))


def check_salomatina_musp(layer: str) -> None:
    """Default μs′ within 1 SD of the measurement over 500–1300 nm, within 2 SD at 1600 nm."""
    props = optical_properties(tissue(layer), [*SALOMATINA_NM, SALOMATINA_EXTRAPOLATED_NM])
    for wavelength, musp in zip(SALOMATINA_NM, props.musp_mm):
        measured, sd = salomatina(layer, "musp_mm-1", wavelength)
        assert abs(musp - measured) <= sd, (layer, wavelength, musp, measured, sd)
    measured, sd = salomatina(layer, "musp_mm-1", SALOMATINA_EXTRAPOLATED_NM)
    assert abs(props.musp_mm[-1] - measured) <= 2 * sd


@pytest.mark.parametrize("layer", ["epidermis", "dermis", "subcutaneous_fat"])
def test_default_layers_reproduce_salomatina_reduced_scattering(layer):
    check_salomatina_musp(layer)


def test_salomatina_check_fails_when_jacques_table1_is_perturbed(perturb_table):
    perturb_table("scattering_jacques2013_table1", "a_prime_cm-1", 1.3)
    with pytest.raises(AssertionError):
        check_salomatina_musp("dermis")


def test_dermis_musp_at_500_nm_within_5_percent_of_jacques_table1():
    # Table 1 row 6 (Salomatina dermis): eq. (1) fit a = 45.3 cm⁻¹; the default uses the eq. (2) fit.
    musp = optical_properties(tissue("dermis"), 500.0).musp_mm
    assert musp == pytest.approx(4.53, rel=0.05)


def test_reduced_scattering_follows_jacques_eq2_and_mus_divides_by_one_minus_g():
    dermis = tissue("dermis")
    props = optical_properties(dermis, 1000.0)
    expected = 4.36 * (0.41 * 2.0 ** -4 + 0.59 * 2.0 ** -0.562)  # Table 1 row 6 at λ = 1000 nm
    assert props.musp_mm == pytest.approx(expected, rel=1e-9)
    assert props.mus_mm == pytest.approx(expected / (1 - 0.9), rel=1e-9)


def test_dermis_absorption_at_the_1450_nm_water_band_matches_salomatina():
    # The one band where the ex vivo μa is set by water, not by residual blood or sample handling.
    measured, sd = salomatina("dermis", "mua_mm-1", 1450.0)
    assert abs(optical_properties(tissue("dermis"), 1450.0).mua_mm - measured) <= sd


def test_default_compositions_keep_jacques_total_water_without_double_counting():
    # Table 3 row 8 (dermis) W = 65 % includes the blood's water; the Tissue stores the extravascular part.
    dermis = tissue("dermis")
    assert dermis.total_water_fraction == pytest.approx(0.65, abs=1e-12)
    assert dermis.water_fraction < 0.65
    blood = tissue("venous_blood")
    assert blood.water_fraction == 0.0 and blood.blood_fraction == 1.0
    assert optical_properties(blood, 1450.0).mua_mm == pytest.approx(
        spectra.blood_mua_mm(1450.0, blood.saturation), rel=1e-12)
    with pytest.raises(ValueError, match="blood_fraction \\+ water_fraction"):
        dataclasses.replace(blood, water_fraction=0.2)


def test_tissue_absorption_is_the_volume_weighted_chromophore_sum():
    sample = Tissue("mix", blood_fraction=0.1, saturation=0.6, water_fraction=0.5, fat_fraction=0.2,
                    melanin_fraction=0.05, musp500_mm=2.0, f_rayleigh=0.2, b_mie=1.0, g=0.9, n=1.4,
                    pheomelanin_ratio=0.25)
    wavelength = np.array([520.0, 940.0, 1210.0, 1450.0])
    expected = (0.1 * spectra.blood_mua_mm(wavelength, 0.6) + 0.5 * spectra.water_mua_mm(wavelength)
                + 0.2 * spectra.lipid_mua_mm(wavelength) + 0.05 * spectra.melanosome_mua_mm(wavelength, 0.25)
                + 0.15 * spectra.matrix_mua_mm(wavelength))  # the rest (15 %) is tissue matrix
    props = optical_properties(sample, wavelength)
    assert sample.matrix_volume_fraction == pytest.approx(0.15, abs=1e-12)
    assert props.mua_mm == pytest.approx(expected, rel=1e-12)
    assert np.all(props.n == 1.4) and np.all(props.g == 0.9)
    without_matrix = dataclasses.replace(sample, matrix_fraction=0.0)
    assert optical_properties(without_matrix, wavelength).mua_mm == pytest.approx(
        expected - 0.15 * spectra.matrix_mua_mm(wavelength), rel=1e-12)


def test_dermis_absorption_in_the_nir_window_is_in_the_in_vivo_range():
    """Without a matrix (protein) term the dermis absorbed 0.003 /mm at 800 nm, ~10x below in vivo
    reports (~0.02-0.04 /mm); with Jacques' bloodless-skin baseline it lies in that range and below
    Salomatina's ex vivo value (0.12 /mm)."""
    mua = optical_properties(tissue("dermis"), 800.0).mua_mm
    assert 0.02 <= mua <= 0.04
    assert spectra.matrix_mua_mm(800.0) * (1 - spectra.BLOODLESS_SKIN_WATER_FRACTION) == pytest.approx(
        0.1 * (0.244 + 85.3 * np.exp(-(800.0 - 154.0) / 66.2)), rel=1e-12)


def test_venous_blood_scattering_is_bosschaart_and_agrees_with_the_literature_column():
    props = optical_properties(tissue("venous_blood"), [470.0, 800.0, 1000.0])
    assert np.all((props.g > 0.97) & (props.g < 0.99))
    # Bosschaart's literature compilation at 800 nm (oxy): μs = 76.73 mm⁻¹, g = 0.9833.
    assert props.g[1] == pytest.approx(0.9833, abs=0.005)
    assert props.musp_mm[1] == pytest.approx(76.73 * (1 - 0.9833), rel=0.10)


@pytest.mark.parametrize("layer, model_layer, tolerance", [
    ("epidermis", "epidermis", 0.016), ("dermis", "dermis", 0.016), ("subcutaneous_fat", "hypodermis", 0.003)])
def test_refractive_index_matches_measured_points(layer, model_layer, tolerance):
    # Ding 2006's points (mean of s and p polarisation) scatter up to 0.015 about its Cauchy fits;
    # Matiatou 2021's fit is within 0.001 of its points (SD <= 0.002). Points >= 470 nm.
    where = ("layer", model_layer)
    wavelength, n_s = spectrum("refractive_index_tissue_points", "n_s_pol", where=where)
    n_p = spectrum("refractive_index_tissue_points", "n_p_pol", where=where)[1]
    n_measured = np.where(np.isnan(n_p), n_s, (n_s + n_p) / 2)
    keep = wavelength >= 470.0
    n_model = optical_properties(tissue(layer), wavelength[keep]).n
    assert np.max(np.abs(n_model - n_measured[keep])) <= tolerance


def test_blood_refractive_index_agrees_with_li_2000_cauchy_fit():
    n_li = 1.357 + 6.9e3 / 800.0 ** 2 + 7.6e8 / 800.0 ** 4  # Li 2000, valid 370–850 nm
    assert optical_properties(tissue("venous_blood"), 800.0).n == pytest.approx(n_li, abs=0.01)


def test_muscle_index_follows_jacques_water_mixing_rule():
    muscle = tissue("muscle")
    n = optical_properties(muscle, [600.0, 1500.0]).n
    assert n == pytest.approx(1.514 - (1.514 - 1.33) * muscle.total_water_fraction)


@pytest.mark.parametrize("name", TISSUE_NAMES)
def test_every_default_has_physical_properties_over_the_band(name):
    props = optical_properties(tissue(name), np.arange(470.0, 1701.0, 10.0))
    assert np.all(props.mua_mm > 0) and np.all(props.mus_mm > props.mua_mm)
    assert np.all((props.g >= 0.9) & (props.g < 1)) and np.all((props.n > 1.33) & (props.n < 1.5))


def test_scalar_input_gives_0d_arrays_and_arrays_keep_shape():
    scalar = optical_properties(tissue("dermis"), 800.0)
    assert all(isinstance(v, np.ndarray) and v.shape == () for v in scalar)
    grid = optical_properties(tissue("muscle"), np.full((2, 3), 900.0))
    assert all(v.shape == (2, 3) for v in grid)


def test_wavelength_2000_nm_raises_naming_field_and_range():
    with pytest.raises(ValueError, match=r"wavelength_nm must be within 470-1700 nm"):
        optical_properties(tissue("dermis"), 2000.0)
    assert optical_properties(tissue("dermis"), 2000.0, allow_extrapolation=True).mua_mm > 0


@pytest.mark.parametrize("field, value, message", [
    ("blood_fraction", -0.1, r"blood_fraction must be a number in \[0, 1\]"),
    ("water_fraction", 1.5, r"water_fraction must be a number in \[0, 1\]"),
    ("melanin_fraction", -0.01, r"melanin_fraction must be a number in \[0, 1\]"),
    ("saturation", float("nan"), r"saturation must be a number in \[0, 1\]"),
    ("fat_fraction", 0.5, r"blood_fraction \+ water_fraction \+ fat_fraction \+ melanin_fraction must be <= 1"),
    ("g", 1.0, r"g must be in \[0, 1\)"),
    ("musp500_mm", -2.0, r"musp500_mm must be a number in \[0, 100\] mm\^-1"),
    ("b_mie", 7.0, r"b_mie must be a number in \[0, 5\]"),
    ("n", 0.9, r"n must be a number in \[1, 2\]"),
    ("n", "glass", r"n must be in \[1, 2\] or one of"),
    ("scattering_model", "mie", r"scattering_model must be one of"),
])
def test_bad_tissue_values_raise_naming_field_and_range(field, value, message):
    with pytest.raises(ValueError, match=message):
        dataclasses.replace(tissue("dermis"), **{field: value})


def test_unknown_default_tissue_raises():
    with pytest.raises(ValueError, match="name must be one of"):
        tissue("bone")
