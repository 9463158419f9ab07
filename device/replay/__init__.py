"""Replay backend: a recorded sequence of frames stands in for the cameras (`stereo.backend:
replay`, recorded with `RecordingStereoRig`; paper 1's `swir_tof.backend: replay`, recorded with
`RecordingSwirTofRig`)."""
from .recorder import RecordingStereoRig
from .stereo import ReplayStereoRig
from .swir_tof import RecordingSwirTofRig, ReplaySwirTofRig

__all__ = ["RecordingStereoRig", "RecordingSwirTofRig", "ReplayStereoRig", "ReplaySwirTofRig"]
