"""Test-wide settings: Hypothesis runs derandomized, so a run is the same on every machine.

The property tests draw their examples from a fixed seed derived from each test (Hypothesis'
``derandomize``): CI gives the same verdict on the same code, as every other test here does.
To explore new examples (a fuzzing session, not CI), set ``HYPOTHESIS_PROFILE=explore``.
"""

import os

from hypothesis import settings

settings.register_profile("default", derandomize=True)
settings.register_profile("explore", derandomize=False)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "default"))
