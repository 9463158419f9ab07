"""The skin surface in images: glare, entry of camera paths, and LED next-event estimation at exit.

Two modes (ARCHITECTURE.md, "The skin surface"):

* `fast`: Fresnel-weighted diffuse transmission plus rough (GGX) specular reflection. Light
  crossing from side A at angle θ is transmitted with T_A(θ) = 1 − F_A(θ) and leaves side B with
  radiance ∝ T_B(θ′) cos θ′. The BTDF f(A→B) = T_A(θ) T_B(θ′) / (π T̄_B), with T̄ the hemispherical
  mean of T cos θ, conserves energy, and because n_A² T̄_A = n_B² T̄_B it obeys the generalised
  reciprocity f(A→B)/n_B² = f(B→A)/n_A². Internal reflection is specular with weight F_B(θ′).
* `exact`: Mitsuba's `roughdielectric` (GGX, roughness α) for entry, exit and internal reflection.

LED light is summed over every diode at each exit (no diode sampling noise).

Texture (`render.texture.SkinScreen`, optional): thin absorbing screens at the surface multiply the
camera path's entry weight and each exit's score by their one-way transmittance, light reflected
internally by exp(−2τ) of the screens below the reflecting surface (melanin), and the glare by the
two-way transmittance of those on top of it (ink). Without a screen none of this is evaluated.

Polarisation: subsurface light is depolarised by the first scattering event (the depolarising HG
model), so it passes each polariser with (T1 + T2)/2. Glare keeps the LED polariser's state; its
Stokes vector is carried through the Fresnel reflection Mueller matrix of the microfacet
(`mi.mueller`) into the camera polariser. Radiometry is per mm²: radiance in W mm⁻² sr⁻¹.
"""
from __future__ import annotations

import math

import numpy as np

from render.backend import dr, mi
from render.lights import LightSampler
from render.texture import SkinScreen
from render.walk import reflect

#: Principal transmittances of the NIR sheet polarisers (render/sensors/firefly_mv_stereo.yaml).
POLARIZER_T1 = 0.8
POLARIZER_T2 = 8e-4


def hemispherical_transmittance(eta: float, nodes: int = 64) -> float:
    """T̄ = 2∫ (1 − F(μ)) μ dμ for light arriving from the side where the index ratio
    (far side / near side) is `eta` (Gauss–Legendre over μ = cos θ)."""
    x, wts = np.polynomial.legendre.leggauss(nodes)
    mu = 0.5 * (x + 1)
    f, _, _, _ = mi.fresnel(mi.Float(mu.astype(np.float32)), mi.Float(eta))
    return float(np.sum(wts * 0.5 * 2 * (1 - np.asarray(f)) * mu))


def _stokes_through(stokes, forward, basis_current, basis_target):
    """Stokes vector re-expressed in another reference basis about the propagation direction."""
    return mi.mueller.rotate_stokes_basis(forward, basis_current, basis_target) @ stokes


class SkinSurface:
    """Skin-surface behaviour for one band: `exit()` is the walk's `SurfaceExit`."""

    def __init__(self, lights: LightSampler, mode: str = "fast", roughness: float = 0.3,
                 camera_polarizer_axis: np.ndarray | None = None, screen: SkinScreen | None = None):
        if mode not in ("fast", "exact"):
            raise ValueError(f"interface: must be 'fast' or 'exact', got {mode!r}")
        if not 0.001 <= roughness <= 1.0:
            raise ValueError(f"roughness: must be in [0.001, 1] (GGX alpha), got {roughness}")
        self.lights = lights
        self.screen = screen
        #: A melanin screen thinner than average raises an internal reflection's weight above the
        #: arriving one (the walk's SurfaceExit contract).
        self.gains = screen is not None and screen.has_melanin
        self.mode = mode
        self.roughness = roughness
        self.microfacet = mi.MicrofacetDistribution(mi.MicrofacetType.GGX, roughness)
        self.camera_pol = None if camera_polarizer_axis is None else np.asarray(camera_polarizer_axis, float)
        t_unpol = (POLARIZER_T1 + POLARIZER_T2) / 2
        self.depolarised_factor = (t_unpol if lights.lights.polarizer_axes is not None else 1.0) * (
            t_unpol if self.camera_pol is not None else 1.0)
        self.set_index(1.4)

    def set_index(self, n_skin: float) -> None:
        """Refractive index of the top layer for this band."""
        self.n = float(n_skin)
        self._n = dr.opaque(mi.Float, self.n)
        self._tbar_air = dr.opaque(mi.Float, hemispherical_transmittance(self.n))
        # n_A² T̄_A = n_B² T̄_B (reciprocity) gives the skin side exactly; integrating it directly
        # would meet the kink at the critical angle (64 nodes: −1.6 % to +1.0 % for n 1.37–1.50)
        self._tbar_skin = dr.opaque(mi.Float, hemispherical_transmittance(self.n) / self.n ** 2)
        if self.mode == "exact":
            self.bsdf = mi.load_dict({"type": "roughdielectric", "distribution": "ggx",
                                      "alpha": self.roughness, "int_ior": self.n, "ext_ior": 1.0})

    # -- helpers --------------------------------------------------------------------------------
    def _transmittance(self, cos_theta, from_skin: bool):
        eta = dr.rcp(self._n) if from_skin else self._n
        f, _, _, _ = mi.fresnel(cos_theta, eta)
        return 1 - f

    def _surface_interaction(self, x, normal, wi_world):
        si = dr.zeros(mi.SurfaceInteraction3f, dr.width(x))
        si.p = x
        si.n = normal
        si.sh_frame = mi.Frame3f(normal)
        si.wi = si.sh_frame.to_local(wi_world)
        return si

    def _context(self, flags):
        ctx = mi.BSDFContext()
        ctx.type_mask = flags
        return ctx

    # -- camera side ----------------------------------------------------------------------------
    def enter(self, x, normal, to_camera, u1, u2):
        """Direction into the tissue and throughput weight of a camera path that hits the skin at x."""
        if self.mode == "fast":
            d_in, t_skin = self.fast_entry(normal, u1, u2)
            cos_c = dr.dot(to_camera, normal)
            weight = self._transmittance(cos_c, False) * t_skin * self.cone / self._tbar_air
            return d_in, self._screened(x, weight * self.depolarised_factor)
        si = self._surface_interaction(x, normal, to_camera)
        bs, weight = self.bsdf.sample(self._context(mi.BSDFFlags.GlossyTransmission), si, u1, mi.Point2f(u2, u1))
        d_in = si.sh_frame.to_world(bs.wo)
        ok = bs.wo.z < 0
        return d_in, self._screened(x, dr.select(ok, weight[0], 0.0) * self.depolarised_factor)

    @property
    def cone(self):
        """Solid-angle share 1/n² of the escape cone (sin θ′ < 1/n) in the projected hemisphere."""
        return dr.rcp(self._n * self._n)

    def fast_entry(self, normal, u1, u2):
        """The `fast` interface's direction into the tissue, cosine-distributed inside the escape
        cone (outside it T_skin = 0), and T_skin(θ′) there. The entry weight is then
        T_air(θ_c)·T_skin(θ′)·(1/n²)/T̄_air: only its first factor depends on the camera."""
        sin_t = dr.sqrt(u1 * self.cone)
        sin_p, cos_p = dr.sincos(2 * dr.pi * u2)
        local = mi.Vector3f(sin_t * cos_p, sin_t * sin_p, dr.safe_sqrt(1 - sin_t * sin_t))
        return mi.Frame3f(-normal).to_world(local), self._transmittance(local.z, True)

    def fast_exit(self, cos_b):
        """The `fast` interface at a photon's arrival from inside at cos θ_b: the radiance it sends
        out per unit Fresnel-weighted irradiance, T_skin(θ_b)/(π T̄_skin), and the reflected share 1 − T_skin."""
        t_b = self._transmittance(cos_b, True)
        return t_b / (math.pi * self._tbar_skin), 1 - t_b

    def camera_factor(self, x, normal, to_camera):
        """What the `fast` interface's entry weight holds beyond `fast_entry`'s: T_air(θ_c), the
        polarisers' depolarised factor and the texture's one-way transmittance at x."""
        return self._screened(x, self._transmittance(dr.dot(to_camera, normal), False) * self.depolarised_factor)

    def _screened(self, x, weight):
        """`weight` times the texture's one-way transmittance at x (unchanged without texture)."""
        return weight if self.screen is None else weight * self.screen.crossing(x)

    def glare(self, x, normal, to_camera, u):
        """Specular reflection of one sampled LED towards the camera (W mm⁻² sr⁻¹), polarised."""
        wi, dist, intensity, led_pol = self.lights.sample(x, u)
        cos_i = dr.dot(wi, normal)
        cos_o = dr.dot(to_camera, normal)
        visible = (cos_i > 0) & (cos_o > 0)
        h = dr.normalize(wi + to_camera)
        frame = mi.Frame3f(normal)
        d = self.microfacet.eval(frame.to_local(h))
        g = self.microfacet.G(frame.to_local(wi), frame.to_local(to_camera), frame.to_local(h))
        cos_ih = dr.maximum(dr.dot(wi, h), 1e-6)
        geometric = d * g / (4 * dr.maximum(cos_i * cos_o, 1e-8)) * intensity * cos_i / (dist * dist)
        fresnel_m = mi.mueller.specular_reflection(cos_ih, self._n)
        k_in = -wi
        s_in = dr.normalize(dr.cross(h, k_in))
        s_out = dr.normalize(dr.cross(h, to_camera))
        if led_pol is None:
            stokes = mi.Vector4f(1, 0, 0, 0)
        else:
            t_unpol = (POLARIZER_T1 + POLARIZER_T2) / 2
            stokes = _stokes_through(mi.Vector4f(t_unpol, (POLARIZER_T1 - POLARIZER_T2) / 2, 0, 0),
                                     k_in, led_pol, s_in)
        stokes = fresnel_m @ stokes
        if self.camera_pol is None:
            value = stokes[0]
        else:
            axis = mi.Vector3f(*[float(c) for c in self.camera_pol])
            axis = dr.normalize(axis - dr.dot(axis, to_camera) * to_camera)
            stokes = _stokes_through(stokes, to_camera, s_out, axis)
            value = (POLARIZER_T1 + POLARIZER_T2) / 2 * stokes[0] + (POLARIZER_T1 - POLARIZER_T2) / 2 * stokes[1]
        if self.screen is not None and self.screen.has_ink:
            value *= dr.exp(-2 * self.screen.optical_depths(x)[0])
        return dr.select(visible, value * geometric, 0.0), dist

    # -- tissue side (the walk's SurfaceExit) -----------------------------------------------------
    def exit(self, p, d, normal, n_inside, w, path_mm, rng):
        """Score every LED seen through the surface from inside; reflect the rest back in."""
        score, dist, w_reflected, d_reflected = self._exit(p, d, normal, w, rng)
        if self.screen is None:
            return score, dist, w_reflected, d_reflected
        ink, melanin = self.screen.optical_depths(p)
        if self.screen.has_melanin:
            w_reflected *= dr.exp(-2 * melanin)
        return score * dr.exp(-(ink + melanin)), dist, w_reflected, d_reflected

    def fresnel_irradiance(self, p, normal):
        """Σ over the diodes of T_air(θ_a) × irradiance (W/mm²) at surface points p, and the mean
        LED distance (mm) with the same weights (`LightSampler.irradiance_sum`)."""
        return self.lights.irradiance_sum(p, normal, lambda wi, cos_a: self._transmittance(cos_a, False))

    def _exit(self, p, d, normal, w, rng):
        cos_b = dr.dot(d, normal)
        if self.mode == "fast":
            per_irradiance, reflected = self.fast_exit(cos_b)
            e_t, dist = self.fresnel_irradiance(p, normal)
            return w * (per_irradiance * e_t), dist, w * reflected, reflect(d, normal)
        si = self._surface_interaction(p, normal, -d)
        ctx = self._context(mi.BSDFFlags.GlossyTransmission)

        def btdf(wi, cos_a):  # Mitsuba's eval includes |cos θo|; irradiance_sum multiplies by cos θa
            return self.bsdf.eval(ctx, si, si.sh_frame.to_local(wi))[0] / dr.maximum(cos_a, 1e-8)

        e_t, dist = self.lights.irradiance_sum(p, normal, btdf)
        bs, w_r = self.bsdf.sample(self._context(mi.BSDFFlags.GlossyReflection), si,
                                   rng.next_float32(), mi.Point2f(rng.next_float32(), rng.next_float32()))
        keep = bs.wo.z < 0
        return w * e_t, dist, dr.select(keep, w * w_r[0], 0.0), si.sh_frame.to_world(bs.wo)
