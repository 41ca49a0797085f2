"""Property-based testing of the theorems: Hypothesis strategies for their problems
(:mod:`verify.testing.strategies`), the properties they promise, checked on runs of the
compiled controller (:mod:`~verify.testing.properties`), and ``tvswarm fuzz``'s engine
(:mod:`~verify.testing.fuzz`)."""
