"""Import Mitsuba 3 / Dr.Jit with a working LLVM and pick the variant for a rig.

Dr.Jit's LLVM backend refuses LLVM 14 and aborts with Debian 12's LLVM 15 ("Cannot select:
fminimum"); LLVM 19 (Debian package `libllvm19`, installed by `run.sh`) works. We point Dr.Jit at it
before the first import unless the user already set `DRJIT_LIBLLVM_PATH`.
"""
from __future__ import annotations

import glob
import os

_LLVM_CANDIDATES = (
    "/usr/lib/x86_64-linux-gnu/libLLVM-19.so",
    "/usr/lib/aarch64-linux-gnu/libLLVM-19.so",
    "/usr/lib/llvm-19/lib/libLLVM-19.so",
)


def _configure_llvm() -> None:
    if "DRJIT_LIBLLVM_PATH" in os.environ:
        return
    for path in _LLVM_CANDIDATES + tuple(sorted(glob.glob("/usr/lib/*/libLLVM-1[6-9]*.so*"), reverse=True)):
        if os.path.exists(path):
            os.environ["DRJIT_LIBLLVM_PATH"] = path
            return


_configure_llvm()

import drjit as dr  # noqa: E402
import mitsuba as mi  # noqa: E402


def has_cuda() -> bool:
    """True when Dr.Jit can use a CUDA device."""
    try:
        return bool(dr.has_backend(dr.JitBackend.CUDA))
    except Exception:  # no driver, no device
        return False


def variant_name(device: str | None = None) -> str:
    """The Mitsuba variant: `cuda_ad_mono` on a GPU, else `llvm_ad_mono`.

    device: "cpu", "cuda" or "auto" (CUDA when a GPU is present); default: the environment variable
    `VEINBENCH_DEVICE`, else "auto". Polarisation is handled by the renderer's own Mueller algebra
    on the few polarised path segments (see NOTES.md), so the mono variants serve every rig.
    """
    device = device or os.environ.get("VEINBENCH_DEVICE", "auto")
    if device not in ("auto", "cpu", "cuda"):
        raise ValueError(f"VEINBENCH_DEVICE: must be one of auto, cpu, cuda (got {device!r})")
    cuda = device == "cuda" or (device == "auto" and has_cuda())
    return "cuda_ad_mono" if cuda else "llvm_ad_mono"


#: The variant every veinbench kernel uses, chosen once per process (types depend on it).
VARIANT = variant_name()
mi.set_variant(VARIANT)

__all__ = ["dr", "mi", "has_cuda", "variant_name", "VARIANT"]
