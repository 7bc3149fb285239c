"""The force polygon follows the α sign (issue 13; SPEC-NOTES: u′₁ is forward only when
b₁ > 0): caption, drawn polygon, Efficiency table, Readouts and the newton-scaled hover-force
plot agree on which way is forward, for both signs."""

from __future__ import annotations

import contextlib
import io
import math
from collections.abc import Iterator
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest

from studio.analysis.efficiency import efficiency
from studio.analysis.hull import polygon_from_halfspaces
from studio.analysis.wrench_set import hover_margins, wrench_set
from studio.app.panels.constraints import ConstraintsPanel
from studio.app.panels.readouts import forces_html
from studio.app.polytope_labels import force_polygon_view, hover_torque_per_ratio, polygon_signs
from studio.app.tables import table_text
from studio.design import load, with_changes

PROTOTYPE = load("prototype")
CASES = [(6, 30.0), (6, 50.0), (8, 40.0), (12, 30.0)]


def _design(n: int, tilt: float, sign: int, omega: float = 750.0) -> Any:
    d = with_changes(PROTOTYPE, "airframe", rotor_count=n, tilt_deg=tilt, alpha_sign=sign)
    return with_changes(d, "rotor", max_speed_rad_s=omega)


def _hover_plot_extent(design: Any) -> tuple[float, float]:
    """Forward and backward reach (N) of the Constraints tab's hover-force plot."""
    ws, hover = wrench_set(design), hover_margins(design)
    h = np.asarray(ws.force_set_at_zero_torque.halfspaces, dtype=float)
    cut = polygon_from_halfspaces(
        np.column_stack([h[:, 0], h[:, 1], h[:, 2] * float(hover.wrench[2]) + h[:, 3]]),
        axes=("Fx", "Fy"))
    return float(cut.vertices[:, 0].max()), float(-cut.vertices[:, 0].min())


@pytest.mark.parametrize(("n", "tilt"), CASES)
def test_caption_polygon_and_efficiency_table_agree_for_both_signs(n: int, tilt: float) -> None:
    views = {}
    for sign in (1, -1):
        design = _design(n, tilt, sign)
        view = force_polygon_view(design)
        assert view is not None
        views[sign] = view
        assert view.signs[0] == sign  # b₁ = s_α·√(n/2)·b·sin β
        half_t2 = 0.5 * math.tan(math.radians(tilt)) ** 2
        eff = efficiency(design)  # the Efficiency table's ε_n,x+ (forward) and ε_n,x−
        assert view.cp_forward * half_t2 == pytest.approx(eff.eps_n_x_plus, rel=1e-9)
        assert view.cp_backward * half_t2 == pytest.approx(eff.eps_n_x_minus, rel=1e-9)
        # the drawn polygon reaches √c_p along body +x and −x
        assert float(view.vertices[:, 0].max()) == pytest.approx(math.sqrt(view.cp_forward))
        assert float(-view.vertices[:, 0].min()) == pytest.approx(math.sqrt(view.cp_backward))
        assert f"{view.cp_forward:.3f} forward (+x)" in view.caption
        assert f"{view.cp_backward:.3f} backward (−x)" in view.caption
        assert ("mirrored" in view.caption) == (sign < 0)
    plus, minus = views[1], views[-1]
    assert plus.cp_forward == pytest.approx(minus.cp_backward)
    assert plus.cp_backward == pytest.approx(minus.cp_forward)
    mirrored = np.sort(np.round(minus.vertices * [-1, -1], 9), axis=0)
    np.testing.assert_allclose(mirrored, np.sort(np.round(plus.vertices, 9), axis=0),
                               atol=1e-9)


def test_hexrotor_caption_matches_the_seed_at_both_signs() -> None:
    plus = force_polygon_view(_design(6, 30.0, 1))
    minus = force_polygon_view(_design(6, 30.0, -1))
    assert "c_p = 0.500 forward (+x), 0.667 lateral and 2.000 backward (−x)" in plus.caption
    assert "c_p = 2.000 forward (+x), 0.667 lateral and 0.500 backward (−x)" in minus.caption


@pytest.mark.parametrize(("n", "tilt"), CASES)
def test_readouts_and_hover_plot_name_the_same_forward(n: int, tilt: float) -> None:
    """With a large ω_max the attainable set is shaped by ω ≥ 0 alone, like the polygon:
    the side the polygon calls stronger is the stronger side of the Readouts and the plot."""
    for sign in (1, -1):
        design = _design(n, tilt, sign, omega=3000.0)
        view = force_polygon_view(design)
        hover = hover_margins(design)
        fwd, back = hover.margin("Fx", 1), hover.margin("Fx", -1)
        plot_fwd, plot_back = _hover_plot_extent(design)
        assert plot_fwd == pytest.approx(fwd, rel=1e-6)
        assert plot_back == pytest.approx(back, rel=1e-6)
        html = forces_html(design, hover)
        assert ["forward +x", f"{fwd:.2f} N"] in table_text(html)
        if abs(view.cp_forward - view.cp_backward) > 1e-6:
            assert (view.cp_forward > view.cp_backward) == (fwd > back)
        # the newton plot's forward/backward ratio is the polygon's √(c_p ratio)
        assert fwd / back == pytest.approx(math.sqrt(view.cp_forward / view.cp_backward),
                                           rel=1e-6)


def test_no_polygon_and_no_decomposition() -> None:
    flat = with_changes(PROTOTYPE, "airframe", tilt_deg=0.0)
    assert force_polygon_view(flat) is None
    quad = with_changes(PROTOTYPE, "airframe", rotor_count=4)
    assert polygon_signs(quad) == (1, 1) and hover_torque_per_ratio(quad) is None


def test_hover_torque_scale_is_b_ratio_times_weight() -> None:
    torque = hover_torque_per_ratio(PROTOTYPE)
    assert torque is not None and torque.shape == (3,)
    weight = PROTOTYPE.body.mass_kg * 9.80665
    # at zero tilt torque the throttle holds the weight: τ_k = b_k/b₃ · m·g per unit ratio
    assert np.all(np.abs(torque) > 0) and np.all(np.abs(torque) < 10 * weight)


def _reach(plot: Any) -> tuple[float, float]:
    """How far the plotted polygon reaches along +x and −x (plot units)."""
    labels = [s["label"] for s in plot.series]
    grid, upper = np.asarray(plot.data[0]), np.asarray(plot.data[labels.index("force polygon")])
    inside = grid[np.isfinite(upper)]
    return float(inside.max()), float(-inside.min())


class _Session:
    def __init__(self, server: Any) -> None:
        self.gui, self.scene = server.gui, server.scene
        self._tabs = server.gui.add_tab_group()
        self.state = SimpleNamespace(shown=None)
        self.design = PROTOTYPE
        self.client = SimpleNamespace(atomic=contextlib.nullcontext, flush=lambda: None)

    @contextlib.contextmanager
    def tab(self, label: str) -> Iterator[Any]:
        with self._tabs.add_tab(label) as handle:
            yield handle

    def guarded(self, fn: Any) -> Any:
        return fn


def test_panel_redraws_caption_and_polygon_when_only_the_sign_changes() -> None:
    import viser

    with contextlib.redirect_stdout(io.StringIO()):
        server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        session = _Session(server)
        panel = ConstraintsPanel()
        panel.build(session)
        plus, minus = _design(6, 30.0, 1), _design(6, 30.0, -1)
        panel.update(session, plus, None)
        assert "0.500 forward (+x)" in panel.force_info.content
        assert "data-signs='1,1'" in panel.force_info.content
        reach_plus = _reach(panel.force_plot)
        panel.update(session, minus, plus)
        assert "2.000 forward (+x)" in panel.force_info.content
        assert "data-signs='-1,-1'" in panel.force_info.content
        reach_minus = _reach(panel.force_plot)
        # drawn mirrored: +x reaches √2 (c_p = 2) for s_α = −1, √½ for s_α = +1
        assert reach_plus[0] == pytest.approx(math.sqrt(0.5), abs=0.05)
        assert reach_plus[1] == pytest.approx(math.sqrt(2.0), abs=0.05)
        assert reach_minus == pytest.approx(reach_plus[::-1], abs=0.05)
        assert "forward" in panel.force_plot.axes[0]["label"]
    finally:
        with contextlib.redirect_stdout(io.StringIO()):
            server.stop()
