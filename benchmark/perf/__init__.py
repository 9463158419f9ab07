"""Speed measurements, each a script whose results are committed under ``results/perf_<name>.{json,md}``:
``python -m benchmark.perf.render`` (renderer vs stock Mitsuba), ``.kernel`` (the kernel estimator's
full-frame cost), ``.dataset`` (dataset generation throughput), ``.detectors`` (vein-extraction
timings) and ``.geometry`` (geometry stage timings)."""
