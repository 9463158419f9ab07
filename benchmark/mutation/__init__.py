"""Mutation testing of the renderer and sensors (issue 16): `python -m benchmark.mutation`."""
