"""Independent transcriptions of the classic vein-extraction papers (see README.md); no code shared with detectors/."""
