"""`veinbench detect` (one image through one method, with an overlay to look at) and
`veinbench train-learned` (the learned baseline's training, as `python -m detectors.learned.train`)."""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

import numpy as np

from detectors import preprocess, registry
from detectors.image_io import read_image, write_png
from detectors.veinmap import VeinMap

#: Overlay colours (BGR): vein pixels are tinted red, centrelines drawn yellow.
VEIN_BGR = np.array([40, 40, 255], np.float32)
CENTRELINE_BGR = np.array([0, 255, 255], np.uint8)


def overlay(image: np.ndarray, veins: VeinMap) -> np.ndarray:
    """The contrast-stretched image in grey with vein pixels tinted red and centrelines in yellow (BGR)."""
    grey = preprocess.saturate_percent(image) * 255.0
    bgr = np.repeat(grey[..., None], 3, axis=2)
    bgr[veins.mask] = 0.45 * bgr[veins.mask] + 0.55 * VEIN_BGR
    out = np.clip(bgr, 0, 255).astype(np.uint8)
    if veins.centreline is not None:
        out[veins.centreline] = CENTRELINE_BGR
    return out


def parse_param(text: str) -> tuple[str, Any]:
    """'key=value' -> (key, value): JSON when it parses (numbers, true/false, [lists]), a comma list
    of such values as a list, else the raw string."""
    key, sep, raw = text.partition("=")
    if not sep or not key:
        raise ValueError(f"--param: expected key=value, got '{text}'")

    def value(s: str) -> Any:
        try:
            return json.loads(s)
        except json.JSONDecodeError:
            return s

    return key.strip(), [value(v) for v in raw.split(",")] if "," in raw and not raw.startswith("[") else value(raw)


def detect(args: argparse.Namespace) -> int:
    if args.list:
        for name in registry.available():
            print(registry.describe(name))
        for reason in registry.plugin_errors().values():
            print(f"(unavailable) {reason}")
        return 0
    if args.method is None or args.image is None:
        raise ValueError("detect: give --method NAME and IMAGE (or --list)")
    params = dict(parse_param(p) for p in args.param)
    detector = registry.get(args.method, **params)
    image = read_image(args.image)
    if args.normalise:
        image = np.clip(image, 0.0, None) / max(float(image.max()), 1e-30)
    elif image.max() > 1.0 or image.min() < 0.0:
        raise ValueError(f"image: values span [{image.min():.4g}, {image.max():.4g}], not [0, 1]; pass --normalise to divide by the maximum")
    roi = read_image(args.mask) > 0.5 if args.mask else None
    start = time.perf_counter()
    veins = detector(image, roi)
    elapsed_ms = (time.perf_counter() - start) * 1e3
    if args.out:
        write_png(args.out, veins.mask.astype(np.uint8) * 255)
    if args.overlay:
        write_png(args.overlay, overlay(image, veins))
    print(
        f"{detector.name}: {int(veins.mask.sum())} vein pixels ({veins.mask.mean():.1%}) in {elapsed_ms:.0f} ms; "
        f"params {json.dumps(detector.params_dict())}"
    )
    return 0


def train_learned(args: argparse.Namespace) -> int:
    from detectors.learned.train import run_from_args

    return run_from_args(args)


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "detect",
        help="extract veins from one image with one method",
        description="Run one vein-extraction method on one image; print a summary, write the mask and an overlay.",
    )
    parser.add_argument("image", nargs="?", type=Path, help="grey-level image (PNG/TIFF 8/16 bit, EXR, .npy)")
    parser.add_argument("--method", help="method name (see --list)")
    parser.add_argument("--param", action="append", default=[], metavar="KEY=VALUE", help="method parameter (repeatable)")
    parser.add_argument("--mask", type=Path, help="optional region-of-interest image (non-zero = inside)")
    parser.add_argument("--out", type=Path, help="write the vein mask as a PNG (0/255)")
    parser.add_argument("--overlay", type=Path, help="write the image with the veins drawn over it (PNG)")
    parser.add_argument("--normalise", action="store_true", help="divide a float image (e.g. EXR radiance) by its maximum")
    parser.add_argument("--list", action="store_true", help="list the methods and their parameters")
    parser.set_defaults(func=detect)

    from detectors.learned.train import add_arguments

    trainer = subparsers.add_parser(
        "train-learned",
        help="train the learned baseline (learned_pixel)",
        description="Train the learned pixel classifier on image/mask pairs and write its weights.",
    )
    add_arguments(trainer)
    trainer.set_defaults(func=train_learned)
