"""“What am I looking at?” notes shown under each panel (with the seed's equation numbers)."""

from __future__ import annotations

AIRFRAME = """\
**What am I looking at?** Rotor *i* sits at azimuth γᵢ = (1−2i)π/n on a circle of
diameter L (Eq 2.4): rotor 1 is front-right and numbering runs clockwise seen from
above. Each motor is turned by its rotor frame — for class S1,
R = R_z(γᵢ+αᵢ)·R_y(βᵢ) (Eq 2.11, Table 2.1) — and pushes along its own z axis
(the straight arrow, thrust b·ω², Eq 2.1). In the fully-actuated solution every
rotor is tilted by β, αᵢ alternates ±90° and the spins alternate (Eq 3.21, 3.25,
3.27). The body frame is FLU: x forward (red), y left (green), z up (blue).
"""

ARM = """\
**What am I looking at?** The aerial manipulator under the body, drawn from the
modified Denavit–Hartenberg table of the seed's Table 5.1: d₁ is the drop from the
body to the arm base, a₃, a₄, a₅ the link lengths, θ₂…θ₅ the servo angles. Its
weight and motion load the airframe through the base wrench of the iterative
Newton–Euler algorithm (§5.2, App. B).
"""

READOUTS = """\
**What am I looking at?** *Fully actuated* means the allocation matrix A of
Γ = A·(ω∘ω) (Eq 2.25–2.27, 3.2) has rank 6: the airframe can push and turn in every
direction independently. The condition number is σ_max/σ_min of A — large means
some directions are expensive; it is infinite (∞) when rank A < 6. Hover speeds are the
minimum-norm rotor speeds that hold the weight (ω² = A⁺·Γ_hover), as a share of ω_max; the
maximum forward and lateral forces are what the rotors can add while still holding hover
(0 ≤ ω ≤ ω_max).
The compensation spans are the cross-spans L_i that restore parallel-airframe roll
and pitch efficiency (Eq 4.17 exact, Eq 4.18 approximate L_j/cos β).
"""

FORCE_POLYGON = """\
**What am I looking at?** The planar forces the rotors can make with zero torque,
each scaled by throttle: forward u′₁/u′₃ against lateral u′₂/u′₃ (Eq 4.8–4.9, for n
rotors Eq 4.13). Outside the polygon some rotor would have to spin backwards. The
circles are the power factors c_p = (u′₁²+u′₂²)/u′₃² = ½, ⅔ and 2 (Fig 4.1, Eq 4.7):
where the polygon touches them are the best pure-forward, lateral and backward
efficiencies (Eq 4.10). A hexrotor's polygon is a triangle — n sides when n is a
multiple of 4, n/2 otherwise.
"""

ATTITUDE = """\
**What am I looking at?** The attitude polytope (in the 3D scene, above and left of the
airframe) holds every combination of roll u′₄/u′₃, pitch u′₅/u′₃ and yaw u′₆/u′₃
effort the rotors can give for a given throttle (Eq 4.11–4.12, for n rotors Eq 4.14;
Fig 4.2–4.13). The plot here is its roll/pitch slice at the chosen yaw ratio: a
hexagon at zero yaw for a hexrotor, deformed at ±15 %, a triangle beyond |u′₆/u′₃| = ⅓.
"""

WRENCH_SET = """\
**What am I looking at?** Beyond the seed, in newtons: the set of body forces the
real rotors can produce with 0 ≤ ωᵢ ≤ ω_max while the torques are held at zero
(a zonotope; in the 3D scene above and right of the airframe, scaled). The dot is the
hover point m·g; the margins say how much force is left in each direction while
hovering — what designers size airframes by.
"""

EFFICIENCY = """\
**What am I looking at?** Power efficiencies of the tilted airframe against a
parallel one of span L_j with the same rotors (Eq 4.5, 4.16): ε > 1 means less power
than the parallel airframe for the same throttle (ε_z = cos²β), roll/pitch (ε_τx = ε_τy)
or yaw (ε_τz); the planar ε_n,x+ = tan²β/4 is the best pure forward force per unit
throttle (Eq 4.7, 4.10). Both spin relations sgn α = ±q₁ are drawn against β (Fig 6.28);
the marker is the current design. The drag term adds to roll/pitch exactly when it
subtracts from yaw, so neither relation wins on both (the seed's Table 6.3 prints its
yaw values under swapped headers — these curves follow Eq 4.5).
"""

ISOCLINES = """\
**What am I looking at?** Cross-span compensation (§4.3, Fig 4.29): the span L_i a tilted
airframe needs to match the roll/pitch efficiency of a parallel airframe of span L_j,
approximately L_j/cos β (Eq 4.18) and exactly |L_j/cos β ± 2q₁(d/b)tan β| (Eq 4.17).
Each line is one airframe class L_j; the marker is this design (β, L).
"""
