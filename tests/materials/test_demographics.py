"""Fitzpatrick type → epidermal melanin and BMI → forearm fat, against the published anchors."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from materials import optical_properties, spectra, tissue
from materials.demographics import FatThicknessModel, melanin_fraction, subcutaneous_fat_thickness_mm


def epidermis_of_type(fitzpatrick: int):
    return dataclasses.replace(tissue("epidermis"), melanin_fraction=melanin_fraction(fitzpatrick))


@pytest.mark.parametrize("wavelength", [500.0, 694.0, 800.0, 940.0, 1300.0, 1650.0])
def test_epidermal_absorption_increases_monotonically_with_fitzpatrick_type(wavelength):
    mua = [optical_properties(epidermis_of_type(t), wavelength).mua_mm for t in range(1, 7)]
    assert np.all(np.diff(mua) > 0)


def test_melanin_mapping_reproduces_its_694_nm_anchors():
    """Derivation check, not independent physics: types I, IV and VI were pinned to the UC Irvine
    in vivo epidermal melanin μa at 694 nm (3–12 cm⁻¹ Caucasian and Asian, ~25 cm⁻¹ African);
    this catches a changed melanin spectrum or table that would move the mapping off its anchors.
    The independent comparison is test_melanin_mapping_separates_skin_groups_at_least_as_tseng_2011."""
    melanin_mua_mm = [melanin_fraction(t) * spectra.eumelanosome_mua_mm(694.0) for t in range(1, 7)]
    assert all(0.3 * 0.99 <= mua <= 1.2 * 1.01 for mua in melanin_mua_mm[:4])
    assert melanin_mua_mm[5] == pytest.approx(2.5, rel=0.05)


def test_694_nm_check_fails_when_the_melanin_table_is_perturbed(perturb_table):
    perturb_table("melanin_extinction_sarna_swartz", "ext_cm-1_per_mg_per_mL", 1.5,
                  rows=lambda table: np.asarray(table["wavelength_nm"]) > 600.0)
    with pytest.raises(AssertionError):
        test_melanin_mapping_reproduces_its_694_nm_anchors()


#: Tseng et al. 2011 (via Jacques 2013, Phys Med Biol 58:R37, Table 3 rows 11, 13, 14): melanosome
#: volume fraction fitted over 600–1000 nm, averaged over a 60 µm epidermis, per Fitzpatrick group.
#: Not used to derive the mapping. The authors' V–VI value "looks low", so its ratios to I–II are
#: lower bounds for a mapping of typical skin.
TSENG_2011_M = {(1, 2): 0.0087, (3, 4): 0.0115, (5, 6): 0.0165}


def test_melanin_mapping_separates_skin_groups_at_least_as_tseng_2011():
    """Independent of the 694 nm anchors: the mapping's mean melanin of types III–IV and V–VI over
    that of types I–II is at least Tseng's in vivo ratio (1.32 and 1.90), and its groups are ordered.
    (The mapping's absolute fractions are 3–8× Tseng's 60 µm averages.)

    Guards against (issue 16) a mapping flattened over the light types while staying inside the
    anchors' 3–12 cm⁻¹ band and strictly increasing: `1: 0.019, 2: 0.037, 3: 0.056` → `1: 0.070,
    2: 0.071, 3: 0.072` passes every other test here."""
    group = {key: np.mean([melanin_fraction(t) for t in key]) for key in TSENG_2011_M}
    light = TSENG_2011_M[(1, 2)]
    for key in ((3, 4), (5, 6)):
        assert group[key] / group[(1, 2)] >= TSENG_2011_M[key] / light, (key, group)
    assert group[(1, 2)] < group[(3, 4)] < group[(5, 6)]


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
    """Against published numbers the model was not fitted to: Störchle 2017's per-site range over
    BMI 18.6–40.3 and Park 2023's antecubital vein depth. (The model's own line and its 1–20 mm
    clip are an ASSUMPTION, checked as such in test_fat_model_clips_at_its_documented_limits.)"""
    bmi = np.arange(10.0, 80.5, 0.5)
    thickness = np.array([subcutaneous_fat_thickness_mm(b) for b in bmi])
    assert np.all(np.diff(thickness) >= 0) and thickness[-1] > thickness[0]
    # Stoerchle 2017: over BMI 18.6-40.3 the 8-site sum is 12-245 mm, i.e. 1.5-31 mm per site.
    for b in (18.6, 40.3):
        assert 1.5 <= subcutaneous_fat_thickness_mm(b) <= 30.6
    # Park 2023: antecubital veins lie 4.81 mm deep, inside the fat under ~1.5 mm of skin.
    assert 1.5 + subcutaneous_fat_thickness_mm(25.0) > 4.81


def test_fat_model_clips_at_its_documented_limits():
    """Regression of the documented assumption (materials.demographics): 2 mm at BMI 18.5, 12 mm at
    BMI 40, linear between, clipped to 1–20 mm. Not a physics check: no published BMI → forearm
    fat regression exists (data/SOURCES.md, bmi_subcutaneous_fat)."""
    assert subcutaneous_fat_thickness_mm(18.5) == pytest.approx(2.0)
    assert subcutaneous_fat_thickness_mm(40.0) == pytest.approx(12.0)
    assert subcutaneous_fat_thickness_mm(10.0) == 1.0 and subcutaneous_fat_thickness_mm(80.0) == 20.0


def test_fat_model_is_a_parameter():
    models = {"forearm": FatThicknessModel(25.0, 8.0, 1.0, 0.5, 30.0)}
    assert subcutaneous_fat_thickness_mm(30.0, models=models) == pytest.approx(13.0)


@pytest.mark.parametrize("bmi, site, message", [
    (5.0, "forearm", r"bmi must be in \[10, 80\] kg/m\^2"), ("fat", "forearm", "bmi must be in"),
    (25.0, "wrist", r"site must be one of \('forearm',\)")])
def test_bad_bmi_or_site_raises(bmi, site, message):
    with pytest.raises(ValueError, match=message):
        subcutaneous_fat_thickness_mm(bmi, site)
