"""Fitzpatrick type → epidermal melanin and BMI → forearm fat, against the published anchors."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from materials import demographics, optical_properties, spectra, tissue
from materials.demographics import FatThicknessModel, melanin_fraction, subcutaneous_fat_thickness_mm


def epidermis_of_type(fitzpatrick: int):
    return dataclasses.replace(tissue("epidermis"), melanin_fraction=melanin_fraction(fitzpatrick))


@pytest.mark.parametrize("wavelength", [500.0, 694.0, 800.0, 940.0, 1300.0, 1650.0])
def test_epidermal_absorption_increases_monotonically_with_fitzpatrick_type(wavelength):
    mua = [optical_properties(epidermis_of_type(t), wavelength).mua_mm for t in range(1, 7)]
    assert np.all(np.diff(mua) > 0)


def test_melanin_mapping_reproduces_in_vivo_epidermal_absorption_at_694_nm():
    # UC Irvine reflectance study (abstract): 3-12 cm^-1 for Caucasian and Asian skin, ~25 cm^-1 African.
    melanin_mua_mm = [melanin_fraction(t) * spectra.eumelanosome_mua_mm(694.0) for t in range(1, 7)]
    assert all(0.3 * 0.99 <= mua <= 1.2 * 1.01 for mua in melanin_mua_mm[:4])
    assert melanin_mua_mm[5] == pytest.approx(2.5, rel=0.05)


def test_694_nm_check_fails_when_the_melanin_table_is_perturbed(perturb_table):
    perturb_table("melanin_extinction_sarna_swartz", "ext_cm-1_per_mg_per_mL", 1.5,
                  rows=lambda table: np.asarray(table["wavelength_nm"]) > 600.0)
    with pytest.raises(AssertionError):
        test_melanin_mapping_reproduces_in_vivo_epidermal_absorption_at_694_nm()


@pytest.mark.parametrize("roman, number", [("I", 1), ("iv", 4), (" VI ", 6)])
def test_roman_and_integer_types_agree(roman, number):
    assert melanin_fraction(roman) == melanin_fraction(number)


@pytest.mark.parametrize("bad", [0, 7, "VII", 2.5, True, None])
def test_bad_fitzpatrick_type_raises_naming_the_range(bad):
    with pytest.raises(ValueError, match=r"fitzpatrick must be 1\.\.6 or 'I'\.\.'VI'"):
        melanin_fraction(bad)


def test_melanin_mapping_is_a_parameter_and_must_be_monotone():
    custom = {t: 0.01 * t for t in range(1, 7)}
    assert melanin_fraction("III", mapping=custom) == 0.03
    with pytest.raises(ValueError, match="mapping must not decrease"):
        melanin_fraction(2, mapping={**custom, 3: 0.001})
    with pytest.raises(ValueError, match="mapping must give a fraction in"):
        melanin_fraction(2, mapping={1: 0.01, 2: 0.02})


def test_forearm_fat_grows_with_bmi_within_published_ranges():
    bmi = np.arange(10.0, 80.5, 0.5)
    thickness = np.array([subcutaneous_fat_thickness_mm(b) for b in bmi])
    assert np.all(np.diff(thickness) >= 0) and thickness[-1] > thickness[0]
    # Stoerchle 2017: over BMI 18.6-40.3 the 8-site sum is 12-245 mm, i.e. 1.5-31 mm per site.
    for b in (18.6, 40.3):
        assert 1.5 <= subcutaneous_fat_thickness_mm(b) <= 30.6
    # Park 2023: antecubital veins lie 4.81 mm deep, inside the fat under ~1.5 mm of skin.
    assert 1.5 + subcutaneous_fat_thickness_mm(25.0) > 4.81
    model = demographics.FAT_THICKNESS_MODELS["forearm"]
    assert thickness.min() == model.min_mm and thickness.max() == model.max_mm


def test_fat_model_is_a_parameter():
    models = {"forearm": FatThicknessModel(25.0, 8.0, 1.0, 0.5, 30.0)}
    assert subcutaneous_fat_thickness_mm(30.0, models=models) == pytest.approx(13.0)


@pytest.mark.parametrize("bmi, site, message", [
    (5.0, "forearm", r"bmi must be in \[10, 80\] kg/m\^2"), ("fat", "forearm", "bmi must be in"),
    (25.0, "wrist", r"site must be one of \('forearm',\)")])
def test_bad_bmi_or_site_raises(bmi, site, message):
    with pytest.raises(ValueError, match=message):
        subcutaneous_fat_thickness_mm(bmi, site)
