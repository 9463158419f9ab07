"""The built-in vein-extraction methods, one module per method (each exposes a tuple `METHODS`)."""
