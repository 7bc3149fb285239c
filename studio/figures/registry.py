"""Every reproduced figure, in the seed's order, with its caption, equations and errata note.

``FIGURES`` is the contract of ``studio figures``: each entry's ``key`` is the file
stem of its output. :func:`figure_infos` lists them; :func:`build` draws one.
"""

from __future__ import annotations

from functools import partial
from typing import Any

from studio.figures import airframe, constraints, efficiency, simulation
from studio.figures.base import FigureContext, FigureInfo

E4_NOTE = ("Eq 4.15 as printed swaps the x/y and roll/pitch labels (README erratum 4); the "
           "studio derives the n-rotor bases from the physics, which reproduces every shape the "
           "text describes.")
SIM_NOTE = ("The seed's Table 6.1 coefficients are garbled (README erratum 3): the reference is "
            "rebuilt from the stated continuity conditions. Gains, motor lag, inertia and rotor "
            "inertia are the studio's documented assumptions (erratum 5, assets/ASSUMPTIONS*.md) "
            "and the gyroscopic term follows the physics, not Eq 2.23's sign (erratum 9), so the "
            "curves match the printed figure in shape, not sample by sample.")


def _c(build: Any) -> Any:
    """Adapt a context-free builder ``build()`` to ``build(context)``."""
    def wrapped(ctx: FigureContext) -> Any:
        return build()
    wrapped.__doc__ = getattr(build, "__doc__", None) or getattr(
        getattr(build, "func", None), "__doc__", None)
    return wrapped


_YAWS: tuple[tuple[float, str, str], ...] = (
    (0.0, "zero-yaw", ""), (0.15, "+15 % yaw", "15% yaw to throttle offset command"),
    (-0.15, "−15 % yaw", "-15% yaw to throttle offset command"),
    (1 / 3, "33 % yaw", "33% yaw to throttle offset command"))


def _hexrotor_attitude(first: int) -> list[FigureInfo]:
    out = []
    for k, (ratio, tag, phrase) in enumerate(_YAWS):
        n0 = first + 3 * k
        slug = "" if ratio == 0 else f"-yaw{round(100 * ratio):+d}"
        shape = constraints.slice_polygon(6, ratio)
        sides = 0 if shape is None else shape.edges
        plane = f" Roll/pitch constraint plane for a {phrase}." if phrase else ""
        out += [
            FigureInfo(
                key=f"fig-4.{n0:02d}-attitude-iso-n6{slug}", number=f"4.{n0}",
                title=f"hexrotor attitude polytope, {tag} slice",
                seed_caption=f"Isometric view of the hexrotor attitude speed constraint"
                             f"{'s' if phrase else ' space'}.{plane}",
                caption=f"The attitude polytope {{Eᵀ(0, 0, 1, u′4, u′5, u′6)/u′3 ≥ 0}} of "
                        f"studio.analysis.polytopes (6 facets, a parallelepiped) with its "
                        f"roll/pitch slice at u′6/u′3 = {ratio:.4g} ({sides} sides).",
                equations=("4.12", "4.14"), note="",
                build=_c(partial(constraints.attitude_iso_figure, 6, ratio)),
                design_dependent=False),
            FigureInfo(
                key=f"fig-4.{n0 + 1:02d}-attitude-top-n6{slug}", number=f"4.{n0 + 1}",
                title=f"hexrotor attitude constraints, top view, {tag}",
                seed_caption=f"Top view of the hexrotor attitude speed constraint"
                             f"{'s' if phrase else ' space'}.{plane}",
                caption=f"The roll/pitch slice at u′6/u′3 = {ratio:.4g}: {sides} sides "
                        "(a hexagon below |u′6/u′3| = 1/3, a triangle from 1/3 on), inside "
                        "the polytope's shadow.",
                equations=("4.12", "4.14"), note="",
                build=_c(partial(constraints.attitude_top_figure, 6, (ratio,))),
                design_dependent=False),
            FigureInfo(
                key=f"fig-4.{n0 + 2:02d}-attitude-front-side-n6{slug}", number=f"4.{n0 + 2}",
                title=f"hexrotor attitude constraints, front and side views, {tag}",
                seed_caption=(f"Roll/pitch constraint plane for a {phrase}. " if phrase else "")
                + "(a) Front view of the hexrotor attitude speed constraint"
                  f"{'s' if phrase else ' space'}. (b) Side view of the hexrotor attitude "
                  f"speed constraint{'s' if phrase else ' space'}.",
                caption="Projections of the attitude polytope onto (u′5, u′6) (front: a "
                        "hexagon) and (u′4, u′6) (side: a square), with the slice plane.",
                equations=("4.12", "4.14"), note="",
                build=_c(partial(constraints.attitude_front_side_figure, 6, ratio)),
                design_dependent=False),
        ]
    return out


def _nrotor(n: int, first: int, *, force: bool) -> list[FigureInfo]:
    name = {4: "quadcopter", 8: "octocopter", 10: "decacopter", 12: "duodecacopter"}[n]
    sides = constraints.polygon_sides(n)
    front, side = constraints.projection_sides(n)
    out: list[FigureInfo] = []
    k = first
    if force:
        out.append(FigureInfo(
            key=f"fig-4.{k:02d}-force-polygon-n{n}", number=f"4.{k}",
            title=f"{name} force polygon",
            seed_caption=f"Projection of force constraints for a fully-actuated {name}.",
            caption=f"The force polygon of studio.analysis.polytopes for n = {n}: {sides} sides "
                    f"({'n' if n % 4 == 0 else 'n/2'}, since n mod 4 "
                    f"{'= 0' if n % 4 == 0 else '≠ 0'}), with the power-factor circles c_p of "
                    "studio.analysis.efficiency.power_factors.",
            equations=("4.9", "4.13", "4.15"), note=E4_NOTE,
            build=_c(partial(constraints.force_polygon_figure, n)), design_dependent=False))
        k += 1
    slice_sides = constraints.slice_polygon(n, 0.0)
    out += [
        FigureInfo(
            key=f"fig-4.{k:02d}-attitude-iso-n{n}", number=f"4.{k}",
            title=f"{name} attitude polytope",
            seed_caption=f"Isometric view of the {name} attitude speed constraints.",
            caption=f"The n = {n} attitude polytope ({n} facets) with the zero-yaw slice.",
            equations=("4.12", "4.14", "4.15"), note=E4_NOTE,
            build=_c(partial(constraints.attitude_iso_figure, n, 0.0)), design_dependent=False),
        FigureInfo(
            key=f"fig-4.{k + 1:02d}-attitude-top-n{n}", number=f"4.{k + 1}",
            title=f"{name} attitude constraints, top view",
            seed_caption=f"Top view of the {name} attitude speed constraints.",
            caption=f"Zero-yaw roll/pitch slice: {0 if slice_sides is None else slice_sides.edges}"
                    " sides, and the slice at u′6/u′3 = 0.3 of reduced order.",
            equations=("4.12", "4.14", "4.15"),
            note=E4_NOTE + (" The text names this view's axes u′4/u′6 and u′5/u′6; they are "
                            "u′4/u′3 and u′5/u′3." if n == 8 else ""),
            build=_c(partial(constraints.attitude_top_figure, n, (0.0, 0.3))),
            design_dependent=False),
        FigureInfo(
            key=f"fig-4.{k + 2:02d}-attitude-front-side-n{n}", number=f"4.{k + 2}",
            title=f"{name} attitude constraints, front and side views",
            seed_caption=f"(a) Front view of the {name} attitude speed constraints. (b) Side "
                         f"view of the {name} attitude speed constraints.",
            caption=f"Projections onto (u′5, u′6) (front, {front} vertices) and (u′4, u′6) "
                    f"(side, {side} vertices).",
            equations=("4.12", "4.14", "4.15"), note=E4_NOTE,
            build=_c(partial(constraints.attitude_front_side_figure, n, 0.0)),
            design_dependent=False),
    ]
    return out


def _all() -> tuple[FigureInfo, ...]:
    figs: list[FigureInfo] = [
        FigureInfo(
            key="fig-3.01-bases", number="3.1", title="physical correspondence of the bases",
            seed_caption="Physical correspondence for (a) UAV throttle control. (b) UAV roll "
                         "control. (c) UAV pitch control. (d) UAV yaw control.",
            caption="Rows E3…E6 of studio.analysis.bases.nrotor_basis(6) on the parallel "
                    "hexrotor: each rotor's change of squared speed per unit effort.",
            equations=("3.28", "3.31"),
            note="Eq 3.31 (E) is garbled in the text (README erratum 4); E is derived from the "
                 "physics and has unit-norm rows.",
            build=airframe.basis_correspondence),
        FigureInfo(
            key="fig-3.02-four-solutions", number="3.2",
            title="the four fully-actuated hexrotor solutions",
            seed_caption="Four solution sets parameterized by the tilt angle β. (a) CCW "
                         "propeller spin, with α = π/2. (b) CW propeller spin, with α = π/2. "
                         "(c) CCW propeller spin, with α = −π/2. (d) CW propeller spin, with "
                         "α = −π/2.",
            caption="α_i = s_α·(−1)^(i+1)·90°, q_i = (−1)^(i+1)·q1 at the design's β "
                    "(studio.analysis.decomposition.fully_actuated_solutions), each with its "
                    "roll/pitch and yaw efficiency (studio.analysis.efficiency): the "
                    "sgn α = −q1 pair is better in roll/pitch, the sgn α = q1 pair in yaw.",
            equations=("3.21", "3.25", "3.27", "3.30"),
            note="Fig 2.1's caption states the opposite spin convention; the studio follows Eq "
                 "2.1 and this figure (q = −1 is counter-clockwise seen from above). No "
                 "solution is better on both roll/pitch and yaw (README erratum 2).",
            build=airframe.four_solutions),
        FigureInfo(
            key="fig-4.01-force-polygon-n6", number="4.1",
            title="hexrotor force polygon with c_p circles",
            seed_caption="Projection of force constraints for a fully-actuated hexrotor.",
            caption="The force polygon {(u′1, u′2)/u′3 : Eᵀ(u′1, u′2, 1, 0, 0, 0) ≥ 0} (a "
                    "triangle) and the power factors c_p = 1/2 (forward), 2/3 (lateral) and 2 "
                    "(backward) where it touches the circles.",
            equations=("4.7", "4.9", "4.10", "4.13"),
            note="The text's ε_n,x+ = 0.06501 at β = π/6 is tan²β/4 = 0.0833 (README erratum "
                 "1). The first axis is forward only for s_α = +1; for s_α = −1 forward and "
                 "backward swap (erratum 7).",
            build=_c(partial(constraints.force_polygon_figure, 6)), design_dependent=False),
    ]
    figs += _hexrotor_attitude(2)
    figs += _nrotor(4, 14, force=False)
    figs += _nrotor(8, 17, force=True)
    figs += _nrotor(10, 21, force=True)
    figs += _nrotor(12, 25, force=True)
    figs += [
        FigureInfo(
            key="studio-yaw-slice-sweep-n6", number="",
            title="hexrotor roll/pitch slice from hexagon to triangle",
            seed_caption="",
            caption="Slices of the hexrotor attitude polytope at u′6/u′3 = 0, 0.15, 0.25, 1/3 "
                    "and 0.5: six vertices merge into three at 1/3, after which the triangle "
                    "only shrinks (§4.2).",
            equations=("4.12", "4.14"), note="", build=constraints.yaw_slice_sweep_figure,
            design_dependent=False),
        FigureInfo(
            key="fig-4.29-isoclines", number="4.29", title="cross-span compensation isoclines",
            seed_caption="Approximate cross-span model compensation isoclines as a function of "
                         "design tilt.",
            caption="L_i = L_j/cos β (Eq 4.18) for common comparator spans, with the exact "
                    "band of Eq 4.17 for the design's d/b "
                    "(studio.analysis.compensation.isoclines) and the design itself.",
            equations=("4.16", "4.17", "4.18"),
            note="Table 6.2 lists the exact spans in the formula's ± order: sgn α = −q1 needs "
                 "the smaller span, sgn α = q1 the larger (README erratum 6).",
            build=efficiency.cross_span_isoclines),
        FigureInfo(
            key="studio-efficiency-vs-beta", number="", title="efficiency against tilt",
            seed_caption="",
            caption="ε_z, ε_τx = ε_τy, ε_n,x+ and ε_τz of the design's rotor count, spans and "
                    "d/b over β for both sign relations "
                    "(studio.analysis.efficiency.efficiency_curves), the design marked.",
            equations=("4.5", "4.7", "4.10", "4.16"),
            note="ε_n,x+ = tan²β/4 holds for s_α = +1; for s_α = −1 forward and backward swap "
                 "(README errata 1, 7). Full actuation is lost where b_yaw or b_roll vanishes "
                 "(erratum 8), where the yaw curve touches zero.",
            build=efficiency.efficiency_vs_beta),
        FigureInfo(
            key="fig-6.12-pose", number="6.12", title="simulated position and attitude",
            seed_caption="Simulated position and attitude of the fully-actuated hexrotor with "
                         "no manipulator.",
            caption="The seed-6.3 scenario (studio.scenarios): ξ_d from 0 to [0.25, 0.5, 1, "
                    "0.1, 0.05, 0.7] (m, rad), η = 0.5, T = 3 s, flown by the backstepping "
                    "controller at 1 kHz; dashed: the reference.",
            equations=("6.1", "6.2", "6.3", "5.1", "5.8"), note=SIM_NOTE,
            build=simulation.pose_fig612),
        FigureInfo(
            key="fig-6.13-rotor-speeds", number="6.13",
            title="filtered and saturated rotor speeds",
            seed_caption="Simulation filtered and saturated rotor effort.",
            caption="Rotor speeds of the same run through the first-order motor model, "
                    "saturated to 0 ≤ ω ≤ ω_max (750 rad/s for the prototype).",
            equations=("2.1", "6.3"), note=SIM_NOTE, build=simulation.rotor_speeds_fig613),
        FigureInfo(
            key="fig-6.14-wrench", number="6.14", title="control effort",
            seed_caption="Control effort of the simulated hexrotor.",
            caption="The rotor wrench A·(ω∘ω) in the body frame during the same run: "
                    "steady-state forward and lateral force together with throttle, roll, "
                    "pitch and yaw.",
            equations=("3.2", "3.5", "6.3"), note=SIM_NOTE, build=simulation.wrench_fig614),
        FigureInfo(
            key="fig-6.28-torque-efficiency", number="6.28",
            title="torque efficiency against design β",
            seed_caption="Torque efficiency metrics as a function of design β.",
            caption="ε_τx = ε_τy (Eq 4.16) and ε_τz (Eq 4.5) of the design's spans over "
                    "β ∈ [0, π] for sgn α = −q1 and sgn α = q1 "
                    "(studio.analysis.efficiency.efficiency_curves); open circles: Table 6.3's "
                    "points as printed (studio.analysis.efficiency.table63_reading).",
            equations=("4.5", "4.16"),
            note="Table 6.3's roll/pitch column uses 2·d/(L_i·b)·sin β where Eq 4.16 has L_j, "
                 "and its yaw values sit under swapped headers (README erratum 2): the curves "
                 "follow Eq 4.16, the open circles the table. By Eq 4.5 the drag term adds to "
                 "roll/pitch exactly when it subtracts from yaw, so no configuration wins both.",
            build=efficiency.torque_efficiency_fig628),
    ]
    keys = [f.key for f in figs]
    if len(set(keys)) != len(keys):  # a programming error, caught by the tests
        raise RuntimeError("duplicate figure keys")
    return tuple(figs)


FIGURES: tuple[FigureInfo, ...] = _all()
"""Every figure ``studio figures`` writes, in order."""


def figure_infos() -> tuple[FigureInfo, ...]:
    """:data:`FIGURES`."""
    return FIGURES


def figure_by_key(key: str) -> FigureInfo:
    """The figure with file stem ``key``; KeyError listing the keys otherwise."""
    for f in FIGURES:
        if f.key == key:
            return f
    raise KeyError(f"unknown figure {key!r}; known: {', '.join(f.key for f in FIGURES)}")


def build(info: FigureInfo, ctx: FigureContext) -> Any:
    """Draw ``info`` for ``ctx`` (a plotly Figure) with the standard size and caption title."""
    fig = info.build(ctx)
    head = f"Fig {info.number}" if info.number else "Studio figure"
    current = fig.layout.title.text or info.title
    fig.update_layout(title={"text": f"{head} — {current}", "font": {"size": 15}},
                      template="plotly_white", margin={"t": 115})
    return fig
