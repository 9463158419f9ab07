"""`python -m benchmark.mutation`: see `benchmark.mutation.runner`."""
import sys

from benchmark.mutation.runner import main

sys.exit(main())
