"""The paper's theory, checked: every proof step of Theorems theoremswarm and
theoremswarmdouble and the Remarks (:mod:`verify.theory.proofs`), the gain conditions
on β sampled along runs and certified by interval arithmetic (:mod:`~verify.theory.gains`),
and the report of ``tvswarm check`` (:mod:`~verify.theory.check_report`)."""
