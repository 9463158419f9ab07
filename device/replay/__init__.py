"""Replay backend: a recorded sequence of stereo frames stands in for the cameras
(`stereo.backend: replay`), recorded from any rig with `RecordingStereoRig`."""
from .recorder import RecordingStereoRig
from .stereo import ReplayStereoRig

__all__ = ["RecordingStereoRig", "ReplayStereoRig"]
