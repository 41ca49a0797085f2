"""Hypothesis profiles: ``ci`` (deterministic, bounded; loaded when CI is set) and
``explore`` (many examples).  Select with ``pytest --hypothesis-profile explore``."""

import os

from hypothesis import HealthCheck, settings

settings.register_profile(
    "ci", derandomize=True, max_examples=25, deadline=None, print_blob=True,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.register_profile("dev", max_examples=25, deadline=None,
                          suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("explore", max_examples=1000, deadline=None,
                          suppress_health_check=[HealthCheck.too_slow])
settings.load_profile("ci" if os.environ.get("CI") else os.environ.get("TVSWARM_HYPOTHESIS", "dev"))

# the assumption-check cache (symbolic.check_cache): tests neither read nor fill the user's
import tempfile  # noqa: E402

if "TVSWARM_CACHE" not in os.environ:
    os.environ["TVSWARM_CACHE"] = tempfile.mkdtemp(prefix="tvswarm-test-cache-")
