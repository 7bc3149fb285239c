"""The rotor table of a free layout (``orientation_class = "free"``): every ``[[rotors]]`` row.

Shown in the Airframe folder while the design is a free layout: a table of all rotors (the
firmware motor number, position, thrust axis, spin, reversibility, the rotor's own b, d,
ω_max and a reversible rotor's reverse b_r, d_r), an editor for one row (choose the row,
edit, *Apply row*), *Add rotor* and *Remove rotor*, and a CSV box: the rows as CSV, to copy
into a spreadsheet and paste back. Every
change goes through :meth:`SessionAPI.propose`, so it is validated like a design file
(a refusal names ``rotors[k].key`` or ``CSV row k, column``) and undone like any edit.

The pure functions (:func:`rotors_csv`, :func:`rotors_from_csv`, :func:`with_rotors`,
:func:`added`, :func:`removed`, :func:`table_html`) hold the logic and are tested headless.
"""

from __future__ import annotations

import csv
import dataclasses
import html
import io
import math
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from studio.app.tables import Column, html_table
from studio.design import Design, DesignError, Problem, validate
from studio.design.rotors import FREE_ROTOR_COUNT_RANGE, RotorSpec, motor_numbers
from studio.geometry import rotor_geometry

if TYPE_CHECKING:
    from studio.app.session_api import SessionAPI

CSV_COLUMNS: tuple[str, ...] = ("x_m", "y_m", "z_m", "axis_x", "axis_y", "axis_z", "spin",
                                "reversible", "motor_number", "thrust_coeff", "drag_coeff",
                                "max_speed_rad_s", "reverse_thrust_coeff", "reverse_drag_coeff")
"""Columns of the rotor CSV (FLU, m; spin +1 CW / −1 CCW; empty optional cells: ``[rotor]``
values, the row's own motor number and, for the reverse coefficients of a reversible rotor,
its forward ones)."""

REQUIRED = CSV_COLUMNS[:7]
"""Columns every row needs."""

MAX_CSV_CHARS = 20_000
"""Longest CSV text read (16 rows need about 2,000 characters)."""

TABLE_COLUMNS = (Column("#", "right"), Column("motor", "right"), Column("spin", nowrap=True),
                 Column("rev."), Column("position (m)", mono=True, nowrap=True),
                 Column("axis", mono=True, nowrap=True),
                 Column("own b, d, ω; b_r, d_r", nowrap=True))
"""Columns of the rotor table."""


def rotors_csv(design: Design) -> str:
    """The rotors of ``design`` (any class: its geometry) as CSV with a header row."""
    g = rotor_geometry(design)
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(CSV_COLUMNS)
    r = design.rotor
    for i in range(g.rotor_count):
        own = [("" if float(v) == float(base) else f"{float(v):.9g}")
               for v, base in ((g.thrust_coeff[i], r.thrust_coeff),
                               (g.drag_coeff[i], r.drag_coeff),
                               (g.max_speed_rad_s[i], r.max_speed_rad_s))]
        spec = design.rotors[i] if design.rotors is not None else None
        back = [("" if spec is None or getattr(spec, key) is None
                 else f"{float(getattr(spec, key)):.9g}")
                for key in ("reverse_thrust_coeff", "reverse_drag_coeff")]
        writer.writerow([*(f"{float(v):.9g}" for v in g.positions_m[i]),
                         *(f"{float(v):.9g}" for v in g.axes[i]), int(g.spin[i]),
                         "true" if g.reversible[i] else "false", int(g.motor_number[i]), *own,
                         *back])
    return out.getvalue()


def _cell(row: dict[str, str], key: str, k: int, problems: list[Problem], *,
          kind: str) -> Any:
    raw = (row.get(key) or "").strip()
    where = f"CSV row {k}, {key}"
    if not raw:
        if key in REQUIRED:
            problems.append(Problem(where, "(empty)", "a value (required column)"))
        return None
    if kind == "bool":
        if raw.lower() in ("true", "1", "yes"):
            return True
        if raw.lower() in ("false", "0", "no"):
            return False
        problems.append(Problem(where, raw[:40], "true or false"))
        return None
    try:
        value = float(raw)
    except ValueError:
        problems.append(Problem(where, raw[:40], "a number"))
        return None
    if not math.isfinite(value):
        problems.append(Problem(where, raw[:40], "a finite number"))
        return None
    if kind == "int":
        if value != int(value):
            problems.append(Problem(where, raw[:40], "a whole number"))
            return None
        return int(value)
    return value


def rotors_from_csv(text: str) -> tuple[RotorSpec, ...]:
    """The ``[[rotors]]`` rows of a pasted CSV (header row optional: without one the columns
    are :data:`CSV_COLUMNS` in order; commas, semicolons or tabs). Refused with
    :class:`DesignError` naming the row and column; the design validates the values."""
    if len(text) > MAX_CSV_CHARS:
        raise DesignError([Problem("CSV", f"{len(text)} characters",
                                   f"at most {MAX_CSV_CHARS} characters")])
    lines = [line for line in text.strip().splitlines() if line.strip()]
    if not lines:
        raise DesignError([Problem("CSV", "(empty)", "one row per rotor: " +
                                   ", ".join(CSV_COLUMNS))])
    dialect = max((",", ";", "\t"), key=lambda sep: lines[0].count(sep))
    rows = list(csv.reader(lines, delimiter=dialect))
    header = [c.strip().lower() for c in rows[0]]
    if set(REQUIRED) <= set(header):
        names, body = header, rows[1:]
        unknown = [c for c in names if c and c not in CSV_COLUMNS]
        if unknown:
            raise DesignError([Problem("CSV header", ", ".join(unknown)[:60],
                                       "columns among " + ", ".join(CSV_COLUMNS))])
    else:
        names, body = list(CSV_COLUMNS), rows
    lo, hi = FREE_ROTOR_COUNT_RANGE
    if not lo <= len(body) <= hi:
        raise DesignError([Problem("CSV", f"{len(body)} rows",
                                   f"from {lo} to {hi} rows, one per rotor")])
    problems: list[Problem] = []
    specs: list[RotorSpec] = []
    for k, cells in enumerate(body, start=1):
        if len(cells) > len(names):
            problems.append(Problem(f"CSV row {k}", f"{len(cells)} cells",
                                    f"at most {len(names)} cells"))
            continue
        row = dict(zip(names, cells, strict=False))
        values = {key: _cell(row, key, k, problems, kind=(
            "bool" if key == "reversible" else "int" if key in ("spin", "motor_number")
            else "float")) for key in CSV_COLUMNS}
        if any(values[key] is None for key in REQUIRED):
            continue
        specs.append(RotorSpec(
            position_m=(values["x_m"], values["y_m"], values["z_m"]),
            axis=(values["axis_x"], values["axis_y"], values["axis_z"]),
            spin=values["spin"], reversible=bool(values["reversible"] or False),
            motor_number=values["motor_number"], thrust_coeff=values["thrust_coeff"],
            drag_coeff=values["drag_coeff"], max_speed_rad_s=values["max_speed_rad_s"],
            reverse_thrust_coeff=values["reverse_thrust_coeff"],
            reverse_drag_coeff=values["reverse_drag_coeff"]))
    if problems:
        raise DesignError(problems[:20])
    return tuple(specs)


def with_rotors(design: Design, rotors: tuple[RotorSpec, ...]) -> Design:
    """``design`` as a free layout with these rotor rows (rotor count follows), validated."""
    airframe = dataclasses.replace(
        design.airframe, rotor_count=len(rotors), orientation_class="free", tilt_deg=None,
        alpha_sign=None, spin_q1=None, cross_span_m=None, alpha_deg=None, beta_deg=None,
        spin=None)
    return validate(dataclasses.replace(design, airframe=airframe, rotors=tuple(rotors)))


def _numbered(design: Design) -> list[RotorSpec]:
    """The rows with every motor number written out (so adding or removing keeps them)."""
    assert design.rotors is not None
    return [dataclasses.replace(r, motor_number=m)
            for r, m in zip(design.rotors, motor_numbers(design.rotors), strict=True)]


def added(design: Design, selected: int) -> Design:
    """A rotor added after row ``selected`` (0-based): in the widest gap between the rotors'
    azimuths, at their mean distance from the z axis and height, thrusting up, spinning
    against the selected rotor, the next motor number."""
    rows = _numbered(design)
    p = np.array([r.position_m for r in rows])
    az = np.sort(np.arctan2(p[:, 1], p[:, 0]))
    gaps = np.diff(np.append(az, az[0] + 2 * np.pi))
    k = int(np.argmax(gaps))
    heading = az[k] + 0.5 * gaps[k]
    radius = float(np.mean(np.hypot(p[:, 0], p[:, 1]))) or 0.2
    new = RotorSpec(position_m=(radius * math.cos(heading), radius * math.sin(heading),
                                float(np.mean(p[:, 2]))),
                    axis=(0.0, 0.0, 1.0), spin=-rows[selected].spin,
                    reversible=rows[selected].reversible, motor_number=len(rows) + 1)
    return with_rotors(design, (*rows[:selected + 1], new, *rows[selected + 1:]))


def removed(design: Design, index: int) -> Design:
    """``design`` without row ``index`` (0-based); the motor numbers above it move down by
    one (they stay 1..n)."""
    rows = _numbered(design)
    gone = rows[index].motor_number or 0
    kept = [dataclasses.replace(r, motor_number=(r.motor_number or 0)
                                - (1 if (r.motor_number or 0) > gone else 0))
            for i, r in enumerate(rows) if i != index]
    return with_rotors(design, tuple(kept))


def table_html(design: Design) -> str:
    """The rotor table (HTML, every value escaped)."""
    g = rotor_geometry(design)
    r = design.rotor

    def vec(v: Any) -> str:
        return "(" + ", ".join(f"{float(x):+.3f}" for x in v) + ")"

    rows = []
    for i in range(g.rotor_count):
        own = []
        for label, v, base in (("b", g.thrust_coeff[i], r.thrust_coeff),
                               ("d", g.drag_coeff[i], r.drag_coeff),
                               ("ω", g.max_speed_rad_s[i], r.max_speed_rad_s)):
            if float(v) != float(base):
                own.append(f"{label} {float(v):.4g}")
        spec = design.rotors[i] if design.rotors is not None else None
        for label, key in (("b_r", "reverse_thrust_coeff"), ("d_r", "reverse_drag_coeff")):
            if spec is not None and getattr(spec, key) is not None:
                own.append(f"{label} {float(getattr(spec, key)):.4g}")
        spin = "CW ↻" if g.spin[i] > 0 else "CCW ↺"
        rows.append(tuple(html.escape(c) for c in (
            str(i + 1), str(int(g.motor_number[i])), spin, "yes" if g.reversible[i] else "no",
            vec(g.positions_m[i]), vec(g.axes[i]), ", ".join(own) or "[rotor]")))
    return ("<div id='studio-rotor-table' style='font-size:0.78em;padding:0 0.3em;"
            "overflow-x:auto'>" + html_table(TABLE_COLUMNS, rows) + "</div>")


SPINS = {"CW ↻ (+1)": 1, "CCW ↺ (−1)": -1}

REVERSE_LABEL = "Reverse b_r, d_r"
"""Label of the row editor's reverse-coefficient field."""


def reverse_text(spec: RotorSpec | None) -> str:
    """The row editor's text for ``spec``'s reverse coefficients (empty: the forward ones)."""
    if spec is None or (spec.reverse_thrust_coeff is None and spec.reverse_drag_coeff is None):
        return ""
    return ", ".join("" if v is None else f"{float(v):.6g}"
                     for v in (spec.reverse_thrust_coeff, spec.reverse_drag_coeff))


def parse_reverse(text: str, k: int) -> tuple[float | None, float | None] | Problem | None:
    """The row editor's reverse coefficients of row ``k`` (0-based): ``None`` for an empty
    field, ``(b_r, d_r)`` (an empty half: that coefficient stays the forward one), or the
    :class:`Problem` naming the field, the text and what is allowed. Ranges are checked by
    the design's validation (``rotors[k].reverse_thrust_coeff`` …)."""
    if not text.strip():
        return None
    parts = [p.strip() for p in text.replace(";", ",").split(",")]
    refused = Problem(f"rotors[{k + 1}] {REVERSE_LABEL}", text[:40],
                      "two numbers b_r, d_r (N·s²/rad², N·m·s²/rad²; one may be empty for the "
                      "forward value), or empty for the forward b, d")
    if len(parts) != 2 or not any(parts):
        return refused
    try:
        values = tuple(float(p) if p else None for p in parts)
    except ValueError:
        return refused
    if any(v is not None and not math.isfinite(v) for v in values):
        return refused
    return values[0], values[1]


class RotorTable:
    """The rotor table widgets (shown only for free layouts)."""

    def __init__(self, session: SessionAPI, leaving: Callable[[Callable[[Any], None]],
                                                               Callable[[Any], None]]) -> None:
        self.session = session
        self._leaving = leaving
        self.handles: list[Any] = []

    def build(self) -> None:
        gui = self.session.gui
        d = self.session.design
        with gui.add_folder("Rotors (free layout)", visible=d.free) as folder:
            self.folder = folder
            self.table = gui.add_html(table_html(d) if d.free else "")
            self.row = gui.add_dropdown("Rotor", ("1",), initial_value="1",
                                        hint="The [[rotors]] row to edit")
            self.row.on_update(self.session.guarded(lambda _e: self._show_row()))
            self.position = gui.add_vector3("Position (m)", (0.0, 0.0, 0.0), step=0.001,
                                            hint="FLU: forward, left, up, from the CoG reference")
            self.axis = gui.add_vector3("Thrust axis", (0.0, 0.0, 1.0), step=0.001,
                                        hint="Thrust direction for positive speed (normalised)")
            self.spin = gui.add_dropdown("Spin", tuple(SPINS), initial_value="CCW ↺ (−1)",
                                         hint="Seen from the thrust side")
            self.reversible = gui.add_checkbox("Reversible", False,
                                               hint="May thrust both ways (3D ESC)")
            self.motor = gui.add_number("Motor number", 1, min=1, max=16, step=1,
                                        hint="The firmware's motor number (1-based, unique)")
            self.own = gui.add_text("Own b, d, ω_max", "",
                                    hint="Optional: three numbers (N·s²/rad², N·m·s²/rad², "
                                         "rad/s), empty for [rotor]'s")
            self.reverse = gui.add_text(
                REVERSE_LABEL, "", hint="Reversible rotors only, optional: thrust and drag "
                "coefficients when it turns backwards (N·s²/rad², N·m·s²/rad²), empty for its "
                "forward b, d")
            self.apply = gui.add_button("Apply row", icon="check")
            self.apply.on_click(self._leaving(lambda _e: self._apply_row()))
            self.add = gui.add_button("Add rotor", icon="plus")
            self.add.on_click(self._leaving(lambda _e: self._propose(
                lambda d: added(d, self._selected(d)), "Added a rotor.")))
            self.remove = gui.add_button("Remove rotor", icon="minus")
            self.remove.on_click(self._leaving(lambda _e: self._propose(
                lambda d: removed(d, self._selected(d)), "Removed a rotor.")))
            self.csv = gui.add_text("Rotors as CSV", rotors_csv(d) if d.free else "",
                                    multiline=True,
                                    hint="Copy into a spreadsheet; paste rows back and apply")
            self.paste = gui.add_button("Apply CSV", icon="table-import")
            self.paste.on_click(self._leaving(lambda _e: self._apply_csv()))
        self.sync(d)

    def _selected(self, design: Design) -> int:
        n = design.airframe.rotor_count
        try:
            k = int(self.row.value) - 1
        except ValueError:
            k = 0
        return min(max(k, 0), n - 1)

    def _propose(self, change: Callable[[Design], Design], info: str) -> None:
        self.session.propose(change, key=None, info=info)

    def _apply_row(self) -> None:
        d = self.session.design
        k = self._selected(d)
        rows = _numbered(d)
        try:
            own = [float(v) for v in self.own.value.replace(";", ",").split(",") if v.strip()]
        except ValueError:
            self.session.show_refusal(DesignError([Problem(
                f"rotors[{k + 1}] own b, d, ω_max", self.own.value[:40],
                "three numbers, or empty for [rotor]'s")]))
            return
        if own and len(own) != 3:
            self.session.show_refusal(DesignError([Problem(
                f"rotors[{k + 1}] own b, d, ω_max", self.own.value[:40],
                "three numbers (b, d, ω_max), or empty for [rotor]'s")]))
            return
        reverse = parse_reverse(str(self.reverse.value), k)
        if isinstance(reverse, Problem):
            self.session.show_refusal(DesignError([reverse]))
            return
        reversible = bool(self.reversible.value)
        new = dataclasses.replace(
            rows[k], position_m=tuple(float(v) for v in self.position.value),
            axis=tuple(float(v) for v in self.axis.value), spin=SPINS[self.spin.value],
            reversible=reversible, motor_number=int(self.motor.value),
            thrust_coeff=own[0] if own else None, drag_coeff=own[1] if own else None,
            max_speed_rad_s=own[2] if own else None,
            # a one-way rotor has no reverse coefficients: unticking Reversible drops them
            reverse_thrust_coeff=reverse[0] if reverse and reversible else None,
            reverse_drag_coeff=reverse[1] if reverse and reversible else None)
        info = f"Rotor {k + 1} changed."
        if reverse and not reversible:
            info = (f"Rotor {k + 1} changed; it is one-way, so its reverse coefficients "
                    "were left out.")
        rows[k] = new
        self._propose(lambda d: with_rotors(d, tuple(rows)), info)

    def _apply_csv(self) -> None:
        try:
            rows = rotors_from_csv(str(self.csv.value))
        except DesignError as exc:
            self.session.show_refusal(exc)
            return
        self._propose(lambda d: with_rotors(d, rows), f"{len(rows)} rotors from the CSV.")

    def _show_row(self) -> None:
        d = self.session.design
        if not d.free:
            return
        g = rotor_geometry(d)
        k = self._selected(d)
        with self.session.syncing_widgets():
            self.position.value = tuple(round(float(v), 6) for v in g.positions_m[k])
            self.axis.value = tuple(round(float(v), 6) for v in g.axes[k])
            self.spin.value = next(label for label, q in SPINS.items() if q == int(g.spin[k]))
            self.reversible.value = bool(g.reversible[k])
            self.motor.value = int(g.motor_number[k])
            spec = d.rotors[k] if d.rotors is not None else None
            own = spec is not None and any(v is not None for v in (
                spec.thrust_coeff, spec.drag_coeff, spec.max_speed_rad_s))
            self.own.value = (f"{float(g.thrust_coeff[k]):.6g}, {float(g.drag_coeff[k]):.6g}, "
                              f"{float(g.max_speed_rad_s[k]):.6g}" if own else "")
            self.reverse.value = reverse_text(spec)

    def sync(self, design: Design) -> None:
        """Show ``design``'s rotors (and hide everything for a design of the seed's classes)."""
        free = design.free
        if self.folder.visible != free:
            self.folder.visible = free
        if not free:
            return
        n = design.airframe.rotor_count
        options = tuple(str(k) for k in range(1, n + 1))
        with self.session.syncing_widgets():
            if tuple(self.row.options) != options:
                keep = self.row.value if self.row.value in options else "1"
                self.row.options = options
                self.row.value = keep
            self.table.content = table_html(design)
            text = rotors_csv(design)
            if self.csv.value != text:
                self.csv.value = text
        self._show_row()
