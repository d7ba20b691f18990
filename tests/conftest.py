"""Test configuration: hypothesis runs derandomized by default, so that a clean clone's suite (CI) gives
the same result every time; ``HYPOTHESIS_PROFILE=explore`` draws fresh random examples (and more of them)
for a developer looking for new counter-examples."""

import os

from hypothesis import settings

settings.register_profile("ci", derandomize=True, deadline=None, print_blob=True)
settings.register_profile("explore", derandomize=False, deadline=None, max_examples=500, print_blob=True)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))
