"""Planar tissue layers (z = −depth, z up out of the skin) with an optional infinite straight
cylinder along y (a vein) inside one of them. Lengths in mm, coefficients in mm⁻¹."""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class Cylinder:
    """An infinite cylinder along y through (x_mm, z = −depth_mm) of radius radius_mm, held by layer
    `layer`, with its own optical coefficients."""

    x_mm: float
    depth_mm: float
    radius_mm: float
    layer: int
    mua_mm: float
    mus_mm: float
    g: float
    n: float


@dataclass(frozen=True)
class LayeredMedium:
    """Layers 0..L−1 from the surface down: `bottoms_mm[k]` is the depth of layer k's lower boundary
    (the last may be inf); per-layer mua_mm, mus_mm (mm⁻¹), g, n; index above (`n_above`) and below a
    finite stack (`n_below`). Region codes: layers 0..L−1, the cylinder L."""

    bottoms_mm: tuple[float, ...]
    mua_mm: tuple[float, ...]
    mus_mm: tuple[float, ...]
    g: tuple[float, ...]
    n: tuple[float, ...]
    n_above: float = 1.0
    n_below: float = 1.0
    cylinder: Cylinder | None = None
    _arrays: dict = field(default=None, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        count = len(self.bottoms_mm)
        for name in ("mua_mm", "mus_mm", "g", "n"):
            if len(getattr(self, name)) != count:
                raise ValueError(f"LayeredMedium.{name}: need {count} values (one per layer), got {len(getattr(self, name))}")
        b = list(self.bottoms_mm)
        if any(not x > 0 for x in b) or any(y <= x for x, y in zip(b, b[1:])) or any(math.isinf(x) for x in b[:-1]):
            raise ValueError(f"LayeredMedium.bottoms_mm: increasing depths > 0 mm, only the last infinite; got {b}")
        c = self.cylinder
        if c is not None:
            top = 0.0 if c.layer == 0 else b[c.layer - 1]
            if not (0 <= c.layer < count and c.depth_mm - c.radius_mm > top and c.depth_mm + c.radius_mm < b[c.layer]):
                raise ValueError(f"LayeredMedium.cylinder: must lie inside layer {c.layer} "
                                 f"({top}..{b[c.layer] if c.layer < count else '?'} mm), got depth {c.depth_mm} "
                                 f"± {c.radius_mm} mm")
        extra = [] if c is None else [c]
        arrays = {
            "z_top": np.array([0.0] + [-x for x in b[:-1]] + [np.inf] * len(extra)),
            "z_bot": np.array([-x for x in b] + [-np.inf] * len(extra)),
            "mua": np.array(list(self.mua_mm) + [e.mua_mm for e in extra]),
            "mus": np.array(list(self.mus_mm) + [e.mus_mm for e in extra]),
            "g": np.array(list(self.g) + [e.g for e in extra]),
            "n": np.array(list(self.n) + [e.n for e in extra]),
        }
        object.__setattr__(self, "_arrays", arrays)

    @property
    def n_layers(self) -> int:
        return len(self.bottoms_mm)

    def array(self, name: str) -> np.ndarray:
        """Per-region array `z_top`, `z_bot` (world z of each layer's boundaries), `mua`, `mus`, `g`, `n`."""
        return self._arrays[name]

    def without_cylinder(self) -> "LayeredMedium":
        return LayeredMedium(self.bottoms_mm, self.mua_mm, self.mus_mm, self.g, self.n, self.n_above, self.n_below)

    def with_similarity(self) -> "LayeredMedium":
        """The similarity relation applied everywhere: g → 0, μs → μs (1 − g)."""
        c = self.cylinder
        cyl = None if c is None else Cylinder(c.x_mm, c.depth_mm, c.radius_mm, c.layer, c.mua_mm,
                                              c.mus_mm * (1 - c.g), 0.0, c.n)
        return LayeredMedium(self.bottoms_mm, self.mua_mm, tuple(m * (1 - g) for m, g in zip(self.mus_mm, self.g)),
                             tuple(0.0 for _ in self.g), self.n, self.n_above, self.n_below, cyl)
