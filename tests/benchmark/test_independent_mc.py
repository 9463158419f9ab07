"""The independent Monte Carlo (benchmark/independent_mc) against published and exact references:
MCML manual Tables 6.1 and 6.2 (Wang & Jacques 1995; van de Hulst's values), the exact half-space
albedo and mean path of isotropic scattering (Chandrasekhar's H-function), the diffusion limit of
the mean path, and its own internal consistencies (fast-model entry normalisation, an invisible
cylinder, next-event vs counted radiance). Tolerances: 3 Monte Carlo standard errors (from batch
spreads) unless stated."""
import math

import numpy as np

from benchmark.independent_mc import diffusion
from benchmark.independent_mc.contrast import vein_contrast
from benchmark.independent_mc.medium import Cylinder, LayeredMedium
from benchmark.independent_mc.slab import slab_reflectance
from benchmark.independent_mc.surfaces import FastSurface, SmoothSurface
from benchmark.independent_mc.tallies import TotalTally
from benchmark.independent_mc.walk import walk


def test_mcml_table_6_1_slab():
    # n = 1 slab, mua 1, mus 9 /mm, g 0.75, 0.2 mm thick: Rd 0.09739, Tt 0.66096
    r = slab_reflectance(LayeredMedium((0.2,), (1.0,), (9.0,), (0.75,), (1.0,)), 200_000, seed=61)
    print(f"\nRd {r.diffuse_reflectance:.5f} ± {r.diffuse_reflectance_se:.5f}, Tt {r.transmittance:.5f} ± {r.transmittance_se:.5f}")
    assert abs(r.diffuse_reflectance - 0.09739) < 3 * r.diffuse_reflectance_se
    assert abs(r.transmittance - 0.66096) < 3 * r.transmittance_se


def test_mcml_table_6_2_semi_infinite_isotropic():
    # n 1.5 half-space, isotropic, albedo 0.9: total reflectance 0.2600 including 0.04 specular
    r = slab_reflectance(LayeredMedium((math.inf,), (0.1,), (0.9,), (0.0,), (1.5,)), 100_000, seed=62)
    total = r.specular + r.diffuse_reflectance
    print(f"\nR total {total:.5f} ± {r.diffuse_reflectance_se:.5f} (specular {r.specular:.4f})")
    assert abs(r.specular - 0.04) < 1e-12
    assert abs(total - 0.2600) < 3 * r.diffuse_reflectance_se


def test_half_space_albedo_and_mean_path_match_exact_transport():
    # index 1, isotropic, mua/mus = 0.01: A = 1 − H(1)√(1 − ω) and ⟨L⟩ = −d ln A/dμa exactly
    mua, mus = 0.01, 1.0
    r = slab_reflectance(LayeredMedium((math.inf,), (mua,), (mus,), (0.0,), (1.0,)), 100_000, seed=63)
    omega = mus / (mua + mus)
    albedo = 1 - diffusion.h_function(1.0, omega) * math.sqrt(1 - omega)
    exact = diffusion.mean_path_isotropic_mm(mua, mus)
    print(f"\nA {r.diffuse_reflectance:.4f} ± {r.diffuse_reflectance_se:.4f} (exact {albedo:.4f}); "
          f"<L> {r.mean_path_mm:.3f} ± {r.mean_path_se:.3f} mm (exact {exact:.3f})")
    assert abs(r.diffuse_reflectance - albedo) < 3 * r.diffuse_reflectance_se
    assert abs(r.mean_path_mm - exact) < 3 * r.mean_path_se


def test_mean_path_reaches_the_extrapolated_boundary_diffusion_limit():
    # mua/mus' = 1e-3: the diffusion limit (z0 + z_b)/(2√(D μa)) holds to ~1 % (the exact limit
    # H(1)/(2√(μa μs)) differs from it by 0.7 %); the zero-boundary z0/(2√(D μa)) is 5/3 too short
    mua, mus = 1e-3, 1.0
    r = slab_reflectance(LayeredMedium((math.inf,), (mua,), (mus,), (0.0,), (1.0,)), 30_000, seed=64)
    ebc = diffusion.mean_path_extrapolated_boundary_mm(mua, mus)
    zbc = diffusion.mean_path_zero_boundary_mm(mua, mus)
    print(f"\n<L> {r.mean_path_mm:.2f} ± {r.mean_path_se:.2f} mm; extrapolated boundary {ebc:.2f}, zero boundary {zbc:.2f}")
    assert abs(r.mean_path_mm - ebc) < 3 * r.mean_path_se + 0.02 * ebc
    assert r.mean_path_mm - zbc > 10 * r.mean_path_se


def test_fast_entry_weights_average_to_the_fresnel_transmittance():
    # the entry BTDF integrates to T_air(θa): E[weight] over the cosine-in-cone samples
    surface = FastSurface(1.42, incidence_deg=40.0)
    w = surface.enter(400_000, np.random.default_rng(65))[3]
    assert abs(w.mean() - surface.t_in) < 3 * w.std() / math.sqrt(w.size)


def test_invisible_cylinder_casts_no_contrast():
    # a cylinder with its host layer's optics changes nothing: contrast 0 within 3 sigma
    layers = dict(bottoms_mm=(0.1, 1.0, math.inf), mua_mm=(0.3, 0.04, 0.03), mus_mm=(3.0, 2.0, 1.8),
                  g=(0.0, 0.0, 0.0), n=(1.42, 1.37, 1.45))
    medium = LayeredMedium(**layers, cylinder=Cylinder(0.0, 2.2, 1.0, 2, 0.03, 1.8, 0.0, 1.45))
    r = vein_contrast(medium, FastSurface(1.42), 100_000, seed=66, batches=8)
    print(f"\ninvisible cylinder: contrast {r.contrast[0]:+.4f} ± {r.contrast_se[0]:.4f}")
    assert abs(r.contrast[0]) < 3 * r.contrast_se[0]


def test_next_event_radiance_matches_counted_exits_near_the_normal():
    # smooth surface, normal incidence: the vertical next-event radiance against the radiance of the
    # packets counted leaving within 10 deg of the normal (within 2 % for the cone average + 3 sigma)
    medium = LayeredMedium((0.075, 0.975, math.inf), (0.29, 0.044, 0.026), (3.2, 1.95, 1.84), (0.0, 0.0, 0.0),
                           (1.42, 1.374, 1.455))
    values = []
    for nee, seed in ((True, 67), (False, 68)):
        surface = SmoothSurface(1.42, cone_edges_deg=(0.0, 10.0))
        per_batch = []
        for child in np.random.SeedSequence(seed).spawn(8):
            tally = TotalTally(1)
            walk(medium, surface, np.zeros(25_000), np.random.default_rng(child), tally, nee_up=nee)
            per_batch.append(tally.total[0] / 25_000)
        values.append((np.mean(per_batch), np.std(per_batch, ddof=1) / math.sqrt(8)))
    (nee_value, nee_se), (count_value, count_se) = values
    print(f"\nradiance at the normal: next-event {nee_value:.4f} ± {nee_se:.4f}, counted 0-10 deg {count_value:.4f} ± {count_se:.4f}")
    assert abs(nee_value - count_value) < 0.02 * count_value + 3 * math.hypot(nee_se, count_se)
