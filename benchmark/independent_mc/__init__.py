"""An independent Monte Carlo of light in layered skin with a vein, in plain NumPy (project issue 11).

It shares no code with `render/` (the veinbench renderer) and takes only the optical inputs from
`scenes`/`materials`: planar layers with smooth Fresnel boundaries, Henyey–Greenstein scattering,
analog absorption, an infinite straight cylinder along y (a vein), laterally uniform illumination.
Modules: `optics` (Fresnel, HG), `medium` (geometry and coefficients), `walk` (the packet walk),
`surfaces` (smooth/collimated and veinbench-`fast` entry/exit models), `tallies`, `slab` (MCML
references), `contrast` (vein contrast), `reference` (per-scene references), `tof` (time-of-flight
skin bias), `diffusion` (diffusion-theory mean path), `scene_medium`/`uniform_scene` (inputs).
"""
