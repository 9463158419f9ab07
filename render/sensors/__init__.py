"""Sensor models (EMVA 1288 cameras, a converging NIR stereo pair, an AMCW TOF camera).

Parameters live in one YAML file per sensor next to this module (`load_sensor(name)`); figures the
stored sources lack are explicit parameters marked ASSUMPTION there.
"""
from .camera_model import CameraModel, pixel_rays
from .config import available_sensors, load_sensor, sensor_from_mapping
from .emva import EmvaParameters, digitise
from .filters import BandpassFilter, Polarizer
from .photon_transfer import PhotonTransfer, photon_transfer
from .quadrature import band_weights, choose_bands, photons_per_joule
from .radiometry import Optics, photoelectrons
from .sensor import Frame, Sensor
from .spectra import LedSpectrum, TabulatedCurve
from .stereo import StereoPair
from .tof import (
    TofCamera,
    TofFrame,
    TofIllumination,
    decode_distance_mm,
    integration_time_s,
    phasor_depth_mm,
    phasors_from_transient,
    unambiguous_range_mm,
)

__all__ = [
    "BandpassFilter", "CameraModel", "EmvaParameters", "Frame", "LedSpectrum", "Optics", "PhotonTransfer",
    "Polarizer", "Sensor", "StereoPair", "TabulatedCurve", "TofCamera", "TofFrame", "TofIllumination",
    "available_sensors", "band_weights", "choose_bands", "decode_distance_mm", "digitise", "integration_time_s",
    "load_sensor", "phasor_depth_mm", "phasors_from_transient", "photoelectrons", "photon_transfer",
    "photons_per_joule", "pixel_rays", "sensor_from_mapping", "unambiguous_range_mm",
]
