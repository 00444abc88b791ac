"""Test-wide settings.

Hypothesis runs with a fixed seed under CI (``CI`` set, or ``HYPOTHESIS_PROFILE=ci``)
so that a run there is reproducible, and with fresh random examples on a developer's
machine (profile ``dev``), so that repeated local runs keep exploring. A failure prints
the example and a ``@reproduce_failure`` blob in both.
"""

import os

from hypothesis import settings

settings.register_profile("ci", derandomize=True, database=None, print_blob=True)
settings.register_profile("dev", print_blob=True)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE") or ("ci" if os.environ.get("CI") else "dev"))
