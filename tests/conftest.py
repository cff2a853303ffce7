"""Test-suite settings: property-based tests run the same examples on every machine (CI included).

``HYPOTHESIS_PROFILE=explore pytest ...`` runs them with fresh random examples (more of them) instead.
"""

import os

from hypothesis import settings

settings.register_profile("saddlewalk", derandomize=True, print_blob=True)
settings.register_profile("explore", derandomize=False, max_examples=200, print_blob=True)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "saddlewalk"))
