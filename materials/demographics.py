"""Demographics → tissue parameters: Fitzpatrick skin type → epidermal melanin, BMI → forearm fat.

Both mappings are weak in the literature; each is an explicit parameter with its derivation here.
"""
from __future__ import annotations

from collections.abc import Mapping
from numbers import Real
from dataclasses import dataclass

_ROMAN = {"I": 1, "II": 2, "III": 3, "IV": 4, "V": 5, "VI": 6}

#: Melanosome volume fraction of the epidermis per Fitzpatrick type (default mapping).
#: No published type → fraction table exists. Derivation: in vivo epidermal melanin μa at 694 nm is
#: 3–12 cm⁻¹ for Caucasian and Asian skin and ≈ 25 cm⁻¹ for African skin (UC Irvine reflectance
#: study, abstract; see data/SOURCES.md). Types I, IV and VI are pinned to 3, 12 and 25 cm⁻¹, II,
#: III and V interpolated (6, 9, 18.5 cm⁻¹), and each μa divided by this library's eumelanosome μa
#: at 694 nm (161 cm⁻¹). The resulting values are below the unverified Jacques 1998 ranges
#: (1.3–6.3 / 11–16 / 18–43 %) and above Tseng 2011's 60 µm-averaged fits (0.9–2 %).
FITZPATRICK_MELANIN_FRACTION: Mapping[int, float] = {
    1: 0.019, 2: 0.037, 3: 0.056, 4: 0.074, 5: 0.115, 6: 0.155}


def fitzpatrick_type(fitzpatrick: int | str) -> int:
    """Fitzpatrick type as 1..6 from 1..6 or "I".."VI"."""
    if isinstance(fitzpatrick, str) and fitzpatrick.strip().upper() in _ROMAN:
        return _ROMAN[fitzpatrick.strip().upper()]
    if isinstance(fitzpatrick, int) and not isinstance(fitzpatrick, bool) and 1 <= fitzpatrick <= 6:
        return fitzpatrick
    raise ValueError(f"fitzpatrick must be 1..6 or 'I'..'VI', got {fitzpatrick!r}")


def melanin_fraction(fitzpatrick: int | str,
                     mapping: Mapping[int, float] = FITZPATRICK_MELANIN_FRACTION) -> float:
    """Epidermal melanosome volume fraction for a Fitzpatrick type, from `mapping` (types 1..6).

    The mapping must cover all six types with fractions in [0, 1] that do not decrease with type.
    """
    values = [mapping.get(t) for t in range(1, 7)]
    if any(v is None or not 0.0 <= v <= 1.0 for v in values):
        raise ValueError(f"mapping must give a fraction in [0, 1] for each type 1..6, got {dict(mapping)}")
    if any(b < a for a, b in zip(values, values[1:])):
        raise ValueError(f"mapping must not decrease with Fitzpatrick type, got {dict(mapping)}")
    return float(mapping[fitzpatrick_type(fitzpatrick)])


@dataclass(frozen=True)
class FatThicknessModel:
    """Subcutaneous fat thickness linear in BMI, clipped: t = t_ref + slope (BMI − BMI_ref)."""

    reference_bmi: float
    thickness_at_reference_mm: float
    slope_mm_per_bmi: float
    min_mm: float
    max_mm: float


#: Default per-site models. ASSUMPTION, not a regression: no published BMI → forearm subcutaneous
#: fat regression was found (data/SOURCES.md, bmi_subcutaneous_fat). The forearm line passes
#: 2 mm at BMI 18.5 and 12 mm at BMI 40, inside the 1.5–31 mm per-site mean range of Störchle 2017
#: (8 sites, BMI 18.6–40.3) and deep enough at BMI 25 (5 mm) to hold antecubital veins at their
#: mean depth 4.81 mm (Park 2023) below ≈ 1.5 mm of skin. Clipped to 1–20 mm.
FAT_THICKNESS_MODELS: Mapping[str, FatThicknessModel] = {
    "forearm": FatThicknessModel(reference_bmi=18.5, thickness_at_reference_mm=2.0,
                                 slope_mm_per_bmi=10.0 / 21.5, min_mm=1.0, max_mm=20.0),
}
#: BMI range accepted (kg/m²).
BMI_RANGE = (10.0, 80.0)


def subcutaneous_fat_thickness_mm(bmi: float, site: str = "forearm",
                                  models: Mapping[str, FatThicknessModel] = FAT_THICKNESS_MODELS) -> float:
    """Subcutaneous fat thickness (mm) at `site` for a body-mass index `bmi` (kg/m²).

    Uses `models[site]` (default: the documented assumption above; pass your own to vary it).
    """
    if isinstance(bmi, bool) or not isinstance(bmi, Real) or not BMI_RANGE[0] <= bmi <= BMI_RANGE[1]:
        raise ValueError(f"bmi must be in [{BMI_RANGE[0]:g}, {BMI_RANGE[1]:g}] kg/m^2, got {bmi!r}")
    if site not in models:
        raise ValueError(f"site must be one of {tuple(models)}, got {site!r}")
    m = models[site]
    thickness = m.thickness_at_reference_mm + m.slope_mm_per_bmi * (bmi - m.reference_bmi)
    return float(min(max(thickness, m.min_mm), m.max_mm))
