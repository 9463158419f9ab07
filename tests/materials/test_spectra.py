"""Chromophore spectra against published numbers, the 1000 nm blood splice, the lipid and melanin
gaps, and the wavelength-range policy."""
from __future__ import annotations

import numpy as np
import pytest

from materials import spectra

# Published reference numbers (mm⁻¹), as quoted in the shared data/optics/SOURCES.md.
PRAHL_800 = {"oxy": 0.437, "deoxy": 0.408}          # Prahl 1998 at 150 g/L
BOSSCHAART_800 = {"oxy": 0.38, "deoxy": 0.47}        # Bosschaart 2014 whole blood
BOSSCHAART_1450 = {"oxy": 2.41, "deoxy": 2.48}
VAN_VEEN_LIPID = {760: 0.00128, 930: 0.0131, 1000: 0.00265}  # van Veen 2005 (0.0128/0.131/0.0265 cm⁻¹)


def check_water_bands() -> None:
    """Water μa: ≈ 0.045 mm⁻¹ at 970 nm (Jacques 2013) and 2.9–3.3 mm⁻¹ at 1450 nm (four data sets)."""
    assert spectra.water_mua_mm(970.0) == pytest.approx(0.045, rel=0.10)
    assert 2.9 <= spectra.water_mua_mm(1450.0) <= 3.3


def isosbestic_nm() -> float:
    """Wavelength (nm) in 700–900 nm where oxy and deoxy whole blood absorb equally."""
    wavelength = np.arange(700.0, 900.0, 0.05)
    diff = spectra.blood_mua_mm(wavelength, 1.0) - spectra.blood_mua_mm(wavelength, 0.0)
    crossing = np.flatnonzero((diff[:-1] < 0) & (diff[1:] >= 0))
    assert crossing.size == 1
    return float(wavelength[crossing[0]])


def test_water_matches_published_bands():
    check_water_bands()


def test_water_check_fails_when_table_is_perturbed(perturb_table):
    perturb_table("water_segelstein1981", "mua_cm-1", 1.15)
    with pytest.raises(AssertionError):
        check_water_bands()


def test_hbo2_hb_isosbestic_point_near_797_800_nm():
    assert 796.0 <= isosbestic_nm() <= 800.0


def test_isosbestic_check_fails_when_prahl_hbo2_is_perturbed(perturb_table):
    perturb_table("hemoglobin_molar_extinction_prahl", "mua_blood_HbO2_150gL_cm-1_derived", 1.10)
    assert not 796.0 <= isosbestic_nm() <= 800.0


@pytest.mark.parametrize("saturation", [0.0, 0.5, 0.75, 1.0])
def test_blood_at_800_nm_within_prahl_bosschaart_spread(saturation):
    def mixed(values):
        return saturation * values["oxy"] + (1 - saturation) * values["deoxy"]

    low, high = sorted([mixed(PRAHL_800), mixed(BOSSCHAART_800)])
    # 1 % margin for the blood's own water (0.8 × 0.002 mm⁻¹), absent from Prahl's numbers.
    assert low * 0.99 <= spectra.blood_mua_mm(800.0, saturation) <= high * 1.01


@pytest.mark.parametrize("saturation", [0.0, 1.0])
def test_blood_splice_at_1000_nm_is_continuous(saturation):
    below, above = spectra.blood_mua_mm([1000.0 - 1e-6, 1000.0 + 1e-6], saturation)
    assert above == pytest.approx(below, rel=1e-4)


@pytest.mark.parametrize("wavelength, saturation", [(1100.0, 1.0), (1450.0, 0.0), (1450.0, 0.75)])
def test_blood_beyond_1100_nm_is_bosschaart_whole_blood(wavelength, saturation):
    table = {1450.0: BOSSCHAART_1450, 1100.0: {"oxy": 0.35, "deoxy": 0.15}}[wavelength]
    expected = saturation * table["oxy"] + (1 - saturation) * table["deoxy"]
    assert spectra.blood_mua_mm(wavelength, saturation) == pytest.approx(expected, rel=1e-9)


def test_blood_water_is_not_counted_twice_in_whole_blood():
    # Bosschaart's μa already holds the blood's water: at the 1450 nm band whole blood absorbs
    # less than pure water (≈ 0.77×); adding water again would give ≈ 1.8×.
    ratio = spectra.blood_mua_mm(1450.0, 0.75) / spectra.water_mua_mm(1450.0)
    assert 0.70 <= ratio <= 0.85


@pytest.mark.parametrize("wavelength", sorted(VAN_VEEN_LIPID))
def test_lipid_follows_van_veen_below_1098_nm(wavelength):
    assert spectra.lipid_mua_mm(wavelength) == pytest.approx(VAN_VEEN_LIPID[wavelength], rel=0.01)


@pytest.mark.parametrize("window, peak", [((900, 960), 930), ((1150, 1260), 1210), ((1350, 1450), 1395)])
def test_lipid_c_h_bands_sit_at_known_wavelengths(window, peak):
    wavelength = np.arange(*window, 0.5)
    assert wavelength[np.argmax(spectra.lipid_mua_mm(wavelength))] == pytest.approx(peak, abs=8)


def test_lipid_gap_above_1598_nm_holds_last_value_or_uses_parameter():
    last = spectra.lipid_mua_mm(1597.85)
    assert spectra.lipid_mua_mm([1650.0, 1700.0]) == pytest.approx([last, last])
    filled = spectra.lipid_mua_mm([1500.0, 1650.0], gap_mua_mm=0.05)
    assert filled[0] == pytest.approx(spectra.lipid_mua_mm(1500.0)) and filled[1] == 0.05
    with pytest.raises(ValueError, match="gap_mua_mm must be >= 0"):
        spectra.lipid_mua_mm(1650.0, gap_mua_mm=-1.0)


def test_melanosomes_are_519_per_cm_at_500_nm_and_pheomelanin_falls_faster():
    assert spectra.eumelanosome_mua_mm(500.0) == pytest.approx(51.9)
    assert spectra.pheomelanosome_mua_mm(500.0) == pytest.approx(51.9)
    wavelength = np.array([600.0, 800.0, 1000.0, 1300.0, 1700.0])
    ratio = spectra.pheomelanosome_mua_mm(wavelength) / spectra.eumelanosome_mua_mm(wavelength)
    assert np.all(np.diff(ratio) < 0) and ratio[-1] < 0.2


@pytest.mark.parametrize("function, end_nm, exponent", [
    (spectra.eumelanosome_mua_mm, 820.26, 2.46), (spectra.pheomelanosome_mua_mm, 829.42, 3.81)])
def test_melanin_power_law_tail_is_continuous_with_jacques_exponent(function, end_nm, exponent):
    at_end, just_after, double = function([end_nm, end_nm + 1e-6, 2 * end_nm - 1e-9])
    assert just_after == pytest.approx(at_end, rel=1e-6)
    assert double / at_end == pytest.approx(2.0 ** -exponent, rel=1e-6)


def test_melanosome_mixture_is_linear_in_pheomelanin_ratio():
    eu, pheo = spectra.eumelanosome_mua_mm(700.0), spectra.pheomelanosome_mua_mm(700.0)
    assert spectra.melanosome_mua_mm(700.0, 0.3) == pytest.approx(0.7 * eu + 0.3 * pheo)


@pytest.mark.parametrize("function", [spectra.water_mua_mm, spectra.lipid_mua_mm,
                                      spectra.eumelanosome_mua_mm, lambda w, *a: spectra.blood_mua_mm(w, 0.5, *a)])
def test_wavelengths_outside_470_1700_nm_raise_unless_asked(function):
    with pytest.raises(ValueError, match=r"wavelength_nm must be within 470-1700 nm"):
        function(2000.0)
    with pytest.raises(ValueError, match=r"wavelength_nm must be within 470-1700 nm"):
        function([500.0, 460.0])
    assert np.isfinite(function(2000.0, True))
    with pytest.raises(ValueError, match=r"wavelength_nm must be within 250-2000 nm"):
        function(2500.0, True)


@pytest.mark.parametrize("saturation", [-0.1, 1.2])
def test_saturation_outside_unit_interval_raises(saturation):
    with pytest.raises(ValueError, match=r"saturation must be in \[0, 1\]"):
        spectra.blood_mua_mm(800.0, saturation)


def test_spectra_are_vectorised_and_keep_shape():
    wavelength = np.array([[500.0, 800.0, 1200.0], [1300.0, 1450.0, 1650.0]])
    for values in (spectra.water_mua_mm(wavelength), spectra.blood_mua_mm(wavelength, 0.7),
                   spectra.lipid_mua_mm(wavelength), spectra.melanosome_mua_mm(wavelength, 0.2)):
        assert values.shape == wavelength.shape
        assert values[1, 1] == pytest.approx(values.ravel()[4])
