"""Theorem ``theoremswarmdouble`` (double integrator, Eq. double + Eq. uswarm): the
claims, one per step of the proof, in proof order.

The step checkers (builders) live by proof part: the closed loop and error system
(Eqs. closeloopswarm, errorsysswarm) in :mod:`.double_loop`, the swarm energy W,
Eq. (dwswarmdbl), Eq. (sgnnorm) and the gain condition in :mod:`.double_energy`, and
W1, Eq. (xvoptimal), Eq. (xvbound) and consensus in :mod:`.double_tracking`.  Each
claim names its checker by the builder's registered name.

Reading of the printed formulas:

* u_i = −Σⱼ∂V_ij/∂x_i − αΣ_{j∈N_i}(v_i − v_j) − βΣ_{j∈N_i} sgn(v_i − v_j) + φ_i
  (Eq. uswarm; φ_i, S_i from :func:`symbolic.derive.agent_terms`); the potential sum
  runs over all j (Definition defswarm item 4), the α, β sums over the graph's edges.
* D is the oriented N × |E| incidence matrix, L = DDᵀ, Π = I_N − (1/N)11ᵀ.
* In Eq. (closeloopswarm) and Eq. (errorsysswarm) no operator joins
  "−βD sgn(DᵀV)" and the column of Σⱼ∂V_ij/∂x_i; the check reads it literally
  (juxtaposed: undefined) and tries '+' and '−'.
"""

from __future__ import annotations

import sympy as sp

# the claims below name builders registered by these modules
from . import double_energy, double_loop, double_tracking  # noqa: F401
from .checks import Candidate
from .factory import claim
from .index import premise_by_index

T2 = "theoremswarmdouble"
HALF = sp.Rational(1, 2)


def claims(ctx):
    out = []
    add = out.append
    fix_all = {"kron": True, "pot_sign": "-", "phi_proj": False}

    add(claim(ctx, "T2.cl.xdot", T2, "closeloopswarm", "Eq. (closeloopswarm): Ẋ = V",
              ("double",), "double.closeloop", {"term": "xdot"}, downstream=("T2.es.x",),
              fail={"term": "xdot", "scale": 2}))
    add(claim(ctx, "T2.cl.alpha", T2, "closeloopswarm",
              "Eq. (closeloopswarm), α term: stack(−αΣ_{j∈N_i}(v_i − v_j)) = −α(L⊗I_m)V "
              "(L = DDᵀ, graphs K_N, P_N, S_N)", ("uswarm",), "double.closeloop",
              {"term": "alpha"}, downstream=("T2.es.v",),
              fail={"term": "alpha", "scale": -1}))
    add(claim(ctx, "T2.cl.beta", T2, "closeloopswarm",
              "Eq. (closeloopswarm), β term as printed: stack(−βΣ_{j∈N_i}sgn(v_i − v_j)) = "
              "−βD sgn(DᵀV)", ("uswarm",), "double.closeloop", {"term": "beta"},
              downstream=("T2.es.v",), pass_={"term": "beta", "kron": True},
              corrections=[Candidate("insert ⊗I_m: −β(D⊗I_m)sgn((Dᵀ⊗I_m)V), as Eq. (dwswarmdbl) "
                                     "writes it", {"term": "beta", "kron": True}, ())]))
    add(claim(ctx, "T2.cl.pot", T2, "closeloopswarm",
              "Eq. (closeloopswarm), potential column: the stacked −Σⱼ∂V_ij/∂x_i of Eq. (uswarm) "
              "appears after −βD sgn(DᵀV) with no operator", ("uswarm",), "double.closeloop",
              {"term": "pot"}, downstream=("T2.es.v", "T2.dw.eq3"),
              pass_={"term": "pot", "pot_sign": "-"},
              corrections=[Candidate("read the missing operator as '+'", {"term": "pot",
                                     "pot_sign": "+"}, ()),
                           Candidate("insert '−' before the column", {"term": "pot",
                                     "pot_sign": "-"},
                                     (("T2.dw.eq3", "double.dw_eq3", {"pot_sign": "-"}),))]))
    add(claim(ctx, "T2.cl.phi", T2, "closeloopswarm",
              "Eq. (closeloopswarm), Φ term: the stacked +φ_i of Eq. (uswarm) is (Π⊗I_m)Φ",
              ("uswarm",), "double.closeloop", {"term": "phi"},
              downstream=("T2.es.v", "T2.sumvdot"), pass_={"term": "phi", "phi_proj": False},
              corrections=[Candidate("drop Π⊗I_m: the Φ term of Eq. (closeloopswarm) is Φ "
                                     "(Π⊗I_m appears only after projecting, in Eq. errorsysswarm)",
                                     {"term": "phi", "phi_proj": False},
                                     (("T2.cl.sum", "double.compact_sum", {}),
                                      ("T2.es.phi", "double.errorsys", {"part": "phi"})))]))
    add(claim(ctx, "T2.cl.sum", T2, "closeloopswarm",
              "Summing the rows of Eq. (closeloopswarm) (as printed, ⊗I_m and '−' inserted) "
              "gives Σⱼv̇_j = Σⱼφ_j, as the per-agent loop does", ("closeloopswarm",),
              "double.compact_sum", {}, downstream=("T2.sumvdot",),
              pass_={"phi_proj": False},
              corrections=[Candidate("drop Π⊗I_m in the Φ term of Eq. (closeloopswarm)",
                                     {"phi_proj": False}, ())]))
    add(claim(ctx, "T2.cl.all", T2, "closeloopswarm",
              "Eq. (closeloopswarm) with the three repairs (⊗I_m, '−', Φ instead of (Π⊗I_m)Φ) "
              "equals the stacked closed loop Eq. (double)+(uswarm) (graphs K_N, P_N, S_N)",
              ("uswarm",), "double.closeloop", dict(term="all", **fix_all),
              downstream=("T2.es.v",), fail=dict(term="all", kron=True, pot_sign="-",
                                                  phi_proj=True)))

    add(claim(ctx, "T2.es.x", T2, "errorsysswarm", "Eq. (errorsysswarm): ė_X = e_V",
              ("double",), "double.errorsys", {"part": "x"}, downstream=("T2.dw.eq1",),
              fail={"part": "x", "scale": 2}))
    add(claim(ctx, "T2.es.pot", T2, "errorsysswarm",
              "(Π⊗I_m)(−stack Σⱼ∂V_ij/∂x_i) = −stack Σⱼ∂V_ij/∂e_Xi (Σᵢs_i = 0 by "
              "rondVijrelation, ∂V_ij/∂x_i = ∂V_ij/∂e_Xi)", ("rondVijrelation",),
              "double.errorsys", {"part": "pot", "pot_sign": "-"}, downstream=("T2.es.v",),
              fail={"part": "pot", "pot_sign": "+"}))
    add(claim(ctx, "T2.es.phi", T2, "errorsysswarm",
              "The Φ term of Eq. (errorsysswarm), (Π⊗I_m)Φ, is the projection of the closed "
              "loop's Φ", (), "double.errorsys", {"part": "phi"}, downstream=("T2.es.v",),
              fail={"part": "phi", "phi_proj_es": False}))
    add(claim(ctx, "T2.es.v", T2, "errorsysswarm",
              "Eq. (errorsysswarm) as printed: ė_V = −α(L⊗I)e_V − βD sgn(Dᵀe_V) [column of "
              "Σⱼ∂V_ij/∂e_Xi, no operator] + (Π⊗I_m)Φ, with ė_V = (Π⊗I_m)·(closed loop)",
              ("closeloopswarm",), "double.errorsys", {"part": "v"},
              downstream=("T2.dw.eq3",), pass_={"part": "v", "kron": True, "pot_sign": "-"},
              corrections=[Candidate("insert ⊗I_m on D and '−' before the column (same repairs "
                                     "as Eq. closeloopswarm)", {"part": "v", "kron": True,
                                                                "pot_sign": "-"},
                                     (("T2.dw.eq3", "double.dw_eq3", {}),))]))

    add(claim(ctx, "T2.W", T2, "W",
              "W = (1/N)ΣᵢΣⱼV_ij + ½e_Vᵀe_V ≥ 0", ("defswarm",), "double.W_nonneg", {},
              downstream=("T2.Linf",), fail={"W_factor": sp.Rational(-1, 2)}))
    dw_down = (("T2.dw.eq2", "double.dw_eq2", {}), ("T2.dw.eq3", "double.dw_eq3", {}),
               ("T2.dw.total", "double.dw_total", {}), ("T2.gain", "double.gain", {}))
    add(claim(ctx, "T2.dw.eq1", T2, "dwswarmdbl",
              "Eq. (dwswarmdbl) first equality: Ẇ = ½ΣΣ(∂V_ij/∂e_Xiᵀe_Vi + ∂V_ij/∂e_Xjᵀe_Vj) "
              "+ e_Vᵀė_V for W as printed (factor 1/N)", ("errorsysswarm",), "double.dw_eq1",
              {}, downstream=("T2.dw.eq2", "T2.dw.eq3", "T2.dw.total", "T2.gain"),
              pass_={"W_factor": HALF},
              corrections=[Candidate("replace the factor 1/N of W by 1/2: "
                                     "W = ½ΣΣV_ij + ½e_Vᵀe_V", {"W_factor": HALF}, dw_down),
                           Candidate("replace the ½ of the first line by 1/N",
                                     {"printed_factor": "1/N"},
                                     (("T2.dw.eq2", "double.dw_eq2", {}),
                                      ("T2.dw.eq3", "double.dw_eq3", {})))]))
    add(claim(ctx, "T2.dw.eq2", T2, "dwswarmdbl",
              "Eq. (dwswarmdbl) second equality (Lemma 3.1 of caoren12, V_ij = V_ji; the paper "
              "cites it for the first equality, but it is this one that uses it): "
              "½ΣΣ(∂V_ij/∂e_Xiᵀe_Vi + ∂V_ij/∂e_Xjᵀe_Vj) = ΣΣ∂V_ij/∂e_Xiᵀe_Vi",
              ("defswarm-1 (V_ij = V_ji)",), "double.dw_eq2", {},
              downstream=("T2.dw.eq3",), fail={"symmetric": False}))
    add(claim(ctx, "T2.dw.eq3", T2, "dwswarmdbl",
              "Eq. (dwswarmdbl) third equality, ė_V from Eq. (errorsysswarm) read with ⊗I_m and "
              "'−': ΣΣ∂V_ij/∂e_Xiᵀe_Vi + e_Vᵀė_V = −αe_Vᵀ(L⊗I)e_V + e_Vᵀ(Π⊗I)Φ − "
              "βe_Vᵀ(D⊗I)sgn((Dᵀ⊗I)e_V)", ("errorsysswarm",), "double.dw_eq3", {},
              downstream=("T2.sgn1",), fail={"pot_sign": "+"}))
    add(claim(ctx, "T2.dw.total", T2, "dwswarmdbl",
              "Eq. (dwswarmdbl) end to end: the derivative of W as printed (1/N) along Eq. "
              "(double)+(uswarm) equals −αe_Vᵀ(L⊗I)e_V + e_Vᵀ(Π⊗I)Φ − βe_Vᵀ(D⊗I)sgn((Dᵀ⊗I)e_V)",
              ("uswarm",), "double.dw_total", {}, downstream=("T2.gain",),
              pass_={"W_factor": HALF},
              corrections=[Candidate("replace the factor 1/N of W by 1/2", {"W_factor": HALF},
                                     (("T2.gain", "double.gain", {}),))]))
    add(claim(ctx, "T2.sgn1", T2, "sgnnorm",
              "Eq. (sgnnorm) first inequality: e_Vᵀ(Π⊗I)Φ − βe_Vᵀ(D⊗I)sgn((Dᵀ⊗I)e_V) ≤ "
              "‖e_V‖₂‖(Π⊗I)Φ‖₂ − β‖(Dᵀ⊗I)e_V‖₁ (Cauchy–Schwarz; yᵀsgn(y) = ‖y‖₁)",
              ("beta>0",), "double.sgnnorm1", {}, downstream=("T2.sgn2",),
              fail={"cs_sign": -1}))
    add(claim(ctx, "T2.sgn2", T2, "sgnnorm",
              "Eq. (sgnnorm) second inequality: ‖y‖₁ ≥ ‖y‖₂ = sqrt(e_Vᵀ(DDᵀ⊗I)e_V)",
              ("beta>0",), "double.sgnnorm2", {}, downstream=("T2.sgn3",),
              fail={"sqrt_form": False}))
    add(claim(ctx, "T2.sgn3", T2, "sgnnorm",
              "Eq. (sgnnorm) third inequality (Lemma eigvalue, e_V ⟂ 1 in each coordinate): "
              "sqrt(e_Vᵀ(L⊗I)e_V) ≥ sqrt(λ₂(L))‖e_V‖₂", ("eigvalue", "G connected"),
              "double.sgnnorm3", {}, downstream=("T2.gain",), fail={"lam": "lambdaN"},
              fail_cases=((3, 1),)))
    add(claim(ctx, "T2.gain", T2, "gain condition => Wdot <= 0",
              "If β√λ₂(L) ≥ ‖(Π⊗I_m)Φ‖₂ (α > 0) then Ẇ ≤ 0 for W as printed",
              ("gain-double", "dwswarmdbl", "sgnnorm"), "double.gain", {},
              downstream=("T2.Linf", "T2.L2"), pass_={"W_factor": HALF},
              corrections=[Candidate("replace the factor 1/N of W by 1/2", {"W_factor": HALF},
                                     ())]))
    add(claim(ctx, "T2.Linf", T2, "W bounded => V_ij in Linf",
              "W ≥ 0, Ẇ ≤ 0 ⇒ V_ij, e_V ∈ L∞: V_12 ≤ (N/2)W(t) − Nc/2 ≤ (N/2)W(0) − Nc/2 and "
              "½‖e_V‖² ≤ W(0) (W with its factor 1/N)",
              ("defswarm",), "double.V_bounded", {}, downstream=("T2.collision",),
              fail={"bound_scale": sp.Rational(1, 4)}))
    add(claim(ctx, "T2.L2", T2, "e_V in L2",
              "Integrating Ẇ ≤ −αe_Vᵀ(L⊗I)e_V ≤ −αλ₂‖e_V‖² gives e_V ∈ L2: needs α > 0 and "
              "λ₂(L(t)) bounded below (true while G(t) stays connected: λ₂ ≥ 2(1 − cos(π/N)))",
              ("alpha>0", "connectivity"), "double.eV_L2", {}, downstream=("T2.H.barbalat",),
              fail={"alpha_zero": True}))
    add(claim(ctx, "T2.collision", T2, "defswarm item 2 (collision)",
              "V_ij bounded ⇒ no collision (Definition defswarm item 2)", ("defswarm-2",),
              "single.no_collision", {}, downstream=(), fail={"potential": "bounded"}))
    add(claim(ctx, "T2.connectivity", T2, "defswarm item 4 (connectivity)",
              "V_ij bounded ⇒ connectivity maintained (Definition defswarm item 4 as printed: "
              "only ∂V_ij/∂r → ∞ as r → R)", ("defswarm-4",), "single.connectivity",
              {} if ctx.generic else {"potential": "model"},
              downstream=("T2.L2",), pass_={"potential": "model"},
              fail={"potential": "item4-only"}, standing=True,
              reading=("Definition defswarm as printed (item 4 asks only ∂V/∂r → ∞ at R)"
                       if ctx.generic else "the spec's own potential"),
              corrections=[Candidate("strengthen item 4 to V_ij → ∞ as r → R for initial "
                                     "neighbours", {"potential": "model"}, ())]))

    add(claim(ctx, "T2.W1", T2, "W1",
              "W1 = ½‖Σ∇f_j‖² + ½‖Σv_j − ΣS_j‖² ≥ 0 with S_i = H_i⁻¹(∂∇f_i/∂t + ∇f_i) as printed "
              "(the printed Σ_{j} v_i, Σ_j S_i read as Σ_j v_j, Σ_j S_j)", (), "double.W1_nonneg",
              {}, downstream=("T2.W1.eq1",), fail={"factor": -1}))
    add(claim(ctx, "T2.W1.eq1", T2, "W1dot eq1",
              "Ẇ1 = (Σ∇f_j)ᵀ(ΣH_jv_j + Σ∂∇f_j/∂t) + (Σv_j − ΣS_j)ᵀ(Σv̇_j − ΣṠ_j) (chain rule)",
              (), "double.W1_eq1", {}, downstream=("T2.W1.eq3",), fail={"with_t": 0}))
    add(claim(ctx, "T2.sumvdot", T2, "W1dot eq2 (sum of closed loop)",
              "Summing Eq. (double) with Eq. (uswarm) over agents (rondVijrelation): Σv̇_j = Σφ_j",
              ("rondVijrelation",), "double.sum_vdot", {}, downstream=("T2.W1.eq3",),
              fail={"beta_form": "sgn_of_sum"}, fail_cases=((3, 1),)))
    s_down = (("T2.W1.eq4", "double.W1_eq4", {}), ("T2.W1.total", "double.W1_total", {}))
    add(claim(ctx, "T2.W1.eq3", T2, "W1dot eq3",
              "Σφ_j − ΣṠ_j can be replaced by −ΣH_j∇f_j: (Σv − ΣS)ᵀ(Σφ − ΣṠ) = "
              "−(Σv − ΣS)ᵀ(ΣH_j∇f_j)", ("uswarm",), "double.W1_eq3", {},
              downstream=("T2.W1.eq4", "T2.W1.total"), pass_={"S_sign": -1},
              corrections=[Candidate("flip the sign of S_i: S_i = −H_i⁻¹(∂∇f_i/∂t + ∇f_i) "
                                     "(W1's second term becomes ½‖Σv_j + ΣH_j⁻¹(∂∇f_j/∂t + ∇f_j)‖²)",
                                     {"S_sign": -1}, s_down),
                           Candidate("flip the sign of ΣṠ_j in the second line only "
                                     "(Σφ_j + ΣṠ_j)", {"Sdot_sign": -1},
                                     (("T2.W1.eq1", "double.W1_eq1", {}),) + s_down)]))
    add(claim(ctx, "T2.Hequal", T2, "H_i = H_j",
              "∇f_i = σx_i + g_i(t) ⇒ H_i = H_j, so ΣH_j∇f_j = H_iΣ∇f_j and ΣH_jv_j = H_iΣv_j",
              ("premise",), "double.W1_Hsub", {}, index=premise_by_index,
              downstream=("T2.W1.eq4",),
              fail={"sigma_per_agent": True}))
    add(claim(ctx, "T2.W1.eq4", T2, "W1dot eq4",
              "−(Σv − ΣS)ᵀ(H_iΣ∇f_j) + (Σ∇f_j)ᵀ(H_iΣv_j + Σ∂∇f_j/∂t) = −(Σ∇f_j)ᵀ(Σ∇f_j)",
              ("premise",), "double.W1_eq4", {}, downstream=("T2.W1.total",),
              pass_={"S_sign": -1},
              corrections=[Candidate("flip the sign of S_i", {"S_sign": -1}, ())]))
    add(claim(ctx, "T2.W1.total", T2, "W1dot",
              "Along Eq. (double)+(uswarm): Ẇ1 = −(Σ∇f_j)ᵀ(Σ∇f_j)", ("premise", "uswarm"),
              "double.W1_total", {}, downstream=("T2.sums",), pass_={"S_sign": -1},
              corrections=[Candidate("flip the sign of S_i", {"S_sign": -1}, ())]))
    add(claim(ctx, "T2.sums", T2, "sum x, sum v",
              "Σⱼx_j → −Σⱼg_j/σ and Σⱼv_j → −Σⱼġ_j/σ: with G = Σ∇f_j, Z = Σv_j + ΣH_j⁻¹(∂∇f_j/∂t "
              "+ ∇f_j), the closed loop gives Ġ = −G + σZ, Ż = −σG (Hurwitz), σΣx + Σg = G, "
              "σΣv + Σġ = Ġ", ("premise",), "double.reduced", {}, downstream=("T2.xvbound",),
              fail={"z_sign": -1}))
    add(claim(ctx, "T2.xvoptimal", T2, "xvoptimal",
              "Eq. (xvoptimal): x* = −Σg_j/(Nσ), v* = −Σġ_j/(Nσ) (= ẋ*)",
              ("premise", "as1", "lem-intro-gradzero"), "double.xvoptimal", {},
              downstream=("T2.xvbound",), fail={"v_factor": 1}))
    add(claim(ctx, "T2.xvbound", T2, "xvbound",
              "Eq. (xvbound): x* = (1/N)Σx_j, v* = (1/N)Σv_j on the limit set (Σ∇f_j = 0, "
              "σΣv_j + Σġ_j = 0)", ("premise", "sum x, sum v"), "double.xvbound", {},
              downstream=("T2.consensus",), fail={"factor": 1}))
    add(claim(ctx, "T2.consensus", T2, "v_i -> v*",
              "v_i = e_Vi + (1/N)Σv_j, so e_V → 0 and (1/N)Σv_j → v* give v_i → v*",
              ("e_V -> 0", "xvbound"), "double.consensus", {}, downstream=(),
              fail={"factor": 1}))
    return out
