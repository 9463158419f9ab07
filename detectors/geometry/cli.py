"""`veinbench calibrate`: camera intrinsics and distortion from images of a chessboard or circle grid."""
from __future__ import annotations

import argparse
import json
import os
from pathlib import Path

import cv2

from .calibration import CalibrationPattern, calibrate_camera


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "calibrate",
        help="calibrate a camera from views of a planar target",
        description="Find a chessboard or symmetric circle grid in each image and fit the OpenCV camera "
        "model (fx, fy, cx, cy in px; k1, k2, p1, p2, k3). Writes the calibration as JSON.",
    )
    parser.add_argument("images", nargs="+", type=Path, help="8-bit grayscale views of the target")
    parser.add_argument("--pattern", choices=("chessboard", "circles"), default="chessboard")
    parser.add_argument("--columns", type=int, required=True, help="inner corners / circles per row")
    parser.add_argument("--rows", type=int, required=True, help="inner corners / circles per column")
    parser.add_argument("--pitch-mm", type=float, required=True, help="corner / circle spacing in mm")
    parser.add_argument("--fix-k3", action="store_true", help="hold k3 at 0 (paper 1's eq. (2) with two terms)")
    parser.add_argument("--out", type=Path, required=True, help="calibration JSON to write")
    parser.set_defaults(func=calibrate)


def calibrate(args: argparse.Namespace) -> int:
    pattern = CalibrationPattern(args.pattern, args.columns, args.rows, args.pitch_mm)
    images = []
    for path in args.images:
        image = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)
        if image is None:
            raise ValueError(f"images: cannot read {path} as an image")
        images.append(image)
    if len({image.shape for image in images}) != 1:
        raise ValueError("images: all views must have the same size")
    result = calibrate_camera(images, pattern, flags=cv2.CALIB_FIX_K3 if args.fix_k3 else 0)
    record = {
        "calibration": result.calibration.to_dict(),
        "rms_px": result.rms_px,
        "used_views": [str(args.images[i]) for i in result.used_views],
        "pattern": {"kind": pattern.kind, "columns": pattern.columns, "rows": pattern.rows, "pitch_mm": pattern.pitch_mm},
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    temporary = args.out.with_name(args.out.name + ".tmp")
    temporary.write_text(json.dumps(record, indent=2) + "\n", encoding="utf-8")
    os.replace(temporary, args.out)
    fx, fy = result.calibration.focal_px
    cx, cy = result.calibration.principal_point_px
    k1, k2, p1, p2, k3 = result.calibration.dist_coeffs
    print(f"{len(result.used_views)}/{len(images)} views, RMS {result.rms_px:.3f} px")
    print(f"fx {fx:.2f} fy {fy:.2f} cx {cx:.2f} cy {cy:.2f} px; k1 {k1:.4f} k2 {k2:.4f} p1 {p1:.2e} p2 {p2:.2e} k3 {k3:.4f}")
    print(f"wrote {args.out}")
    return 0
