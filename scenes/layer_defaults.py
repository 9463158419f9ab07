"""Default epidermis and dermis thickness (mm) per anatomical region, with the source of each value.

Numbers are from the project's tissue-optics tables (`skin_layer_thickness.csv`, abstracts only).
Where no measurement for the region was found the value is a stated assumption; scenes can always
give `layers.<name>.thickness_mm` explicitly.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

__all__ = ["Region", "LayerDefault", "LAYER_DEFAULTS", "default_thickness_mm"]

#: Anatomical regions a scene site can stand for.
Region = Literal["hand_dorsum", "wrist_anterior", "forearm_anterior", "antecubital_fossa"]


@dataclass(frozen=True)
class LayerDefault:
    """A default layer thickness and where it comes from."""

    thickness_mm: float
    source: str


_FOREARM_EPIDERMIS = LayerDefault(
    0.0183 + 0.0566,
    "Sandby-Moller et al. 2003 Acta Derm Venereol 83:410, dorsal forearm: stratum corneum 18.3 um "
    "+ cellular epidermis 56.6 um (histology, n = 71); used for all arm regions (no volar data)",
)
_DERMIS_GAP = (
    "assumption: no measured forearm/wrist dermis thickness in the project data (gap recorded in "
    "SOURCES.md); a plausible adult value"
)

LAYER_DEFAULTS: dict[str, dict[str, LayerDefault]] = {
    "hand_dorsum": {
        "epidermis": LayerDefault(
            0.09975,
            "Xu et al. 2017 J Am Acad Dermatol 77:1133, meta-analysis mean over all sites "
            "(99.75 um); no hand-dorsum epidermis value was found",
        ),
        "dermis": LayerDefault(
            2.115, "Oltulu et al. 2018 Turk J Plast Surg 26:56, dorsum of hand (women), 2115 +- 946 um"
        ),
    },
    "wrist_anterior": {
        "epidermis": _FOREARM_EPIDERMIS,
        "dermis": LayerDefault(1.0, _DERMIS_GAP),
    },
    "forearm_anterior": {
        "epidermis": _FOREARM_EPIDERMIS,
        "dermis": LayerDefault(1.2, _DERMIS_GAP),
    },
    "antecubital_fossa": {
        "epidermis": _FOREARM_EPIDERMIS,
        "dermis": LayerDefault(1.2, _DERMIS_GAP),
    },
}


def default_thickness_mm(region: Region, layer: Literal["epidermis", "dermis"]) -> float:
    """Default thickness (mm) of `layer` at `region`."""
    try:
        return LAYER_DEFAULTS[region][layer].thickness_mm
    except KeyError:
        raise ValueError(
            f"region/layer: no default for {region!r}/{layer!r}; regions {sorted(LAYER_DEFAULTS)}, "
            "layers ['epidermis', 'dermis']"
        ) from None
