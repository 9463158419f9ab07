"""Geometry stage of the detectors: calibration, TOF undistortion and TOF→SWIR registration, mapping of
vein pixels onto the TOF surface, stereo 3D, the cannulation-site score Ψ, needle detection and tracking.

Units: px for image coordinates, mm for 3D points; camera frames in OpenCV convention.
"""
from .calibration import CalibrationPattern, CalibrationResult, calibrate_camera, find_pattern, stereo_calibrate
from .camera import CameraCalibration, sr4000_calibration
from .distortion import Undistorter, distort_pixels, radial_distort_normalized, undistort_pixels
from .needle import NeedleDetection, detect_needle, grayscale_hough_line
from .registration import RansacResult, Rigid2D, fit_rigid_2d, ransac_rigid_2d
from .site import VeinSegment, best_site, multiscale_vesselness, segments_from_mask, suitability
from .stereo import Rectification, StereoRig, disparity_px, points_from_disparity, rectify, sgbm_matcher, vein_points_3d
from .surface_mapping import SwirToTofMapping, swir_pixels_to_tof_points
from .tracking import NeedleTracker, PointTracker

__all__ = [
    "CalibrationPattern", "CalibrationResult", "CameraCalibration", "NeedleDetection", "NeedleTracker",
    "PointTracker", "RansacResult", "Rectification", "Rigid2D", "StereoRig", "SwirToTofMapping", "Undistorter",
    "VeinSegment",
    "best_site", "calibrate_camera", "detect_needle", "disparity_px", "distort_pixels", "find_pattern",
    "fit_rigid_2d", "grayscale_hough_line", "multiscale_vesselness", "points_from_disparity",
    "radial_distort_normalized", "ransac_rigid_2d", "rectify", "segments_from_mask", "sgbm_matcher",
    "sr4000_calibration", "stereo_calibrate", "suitability", "swir_pixels_to_tof_points", "undistort_pixels",
    "vein_points_3d",
]
