"""The claim graph of the estimator laws' theorem (verify.theory.proofs.estimator): the
premises of each step and the theorem's conclusions, read by
:mod:`verify.theory.proofs.status` (kept apart so that status needs no proof code)."""

PREMISES = {
    "E.dat": ("E.H.G0", "E.H.solutions"),
    "E.finite": ("E.sum", "E.dat", "E.H.gain"),
    "E.invert": ("E.H.as1",),
    "E.track": ("E.finite", "E.invert", "E.rond"),
    "E.xvbound": ("E.track", "E.H.as1", "E.H.gradzero"),
    "E.swarm": ("E.finite", "E.rond", "E.H.defswarm"),
    "E.W.bounded": ("E.swarm", "E.H.transient"),
    "E.connectivity": ("E.W.bounded", "E.H.defswarm", "E.H.G0"),
    "E.collision": ("E.W.bounded", "E.H.defswarm"),
    "E.consensus": ("E.finite", "E.H.graph"),
    "E.agents": ("E.consensus", "E.xvbound"),
}
CONCLUSIONS = (("centre tracks x*", "E.xvbound"),
               ("every agent tracks x*", "E.agents"),
               ("connectivity maintained", "E.connectivity"),
               ("collision avoidance", "E.collision"))
