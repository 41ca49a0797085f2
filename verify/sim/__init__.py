"""Simulation: the closed loop in C (:mod:`verify.sim.harness`: sim.c, its build and
ctypes loader), initial states (:mod:`~verify.sim.initial`), the :class:`Trajectory`
records (:mod:`~verify.sim.trajectory`), the independent NumPy reference
(:mod:`~verify.sim.reference`, driven by :class:`symbolic.numeric.NumericTerms`), x*(t)
(:mod:`~verify.sim.xstar`), metrics (:mod:`~verify.sim.metrics`) and one spec end to end
(:mod:`~verify.sim.pipeline`)."""
