"""The circular spline a clearance is measured against (SPEC.md §7), as a radial height R_cs(Θ).

The right half of CS tooth space 0 (Θ ≥ 0, clockwise from +Y2) is a graph R = R_cs(Θ): the root
arc at r_f2, the radial step down to the top of the flank, the flank (R falling as Θ grows), and
the tip land at r_a2 up to the tooth axis Θ = π/z2.  The left half is its mirror and the pattern
repeats every 2π/z2, so one table of knots describes the whole ring.  CS material is where
R > R_cs(Θ).

Definitions (``analysis.cs_definition`` and friends):

- ``envelope``: the exact conjugate of the FS (:func:`swgcad.meshing.conjugate.solve`), generated under
  ``design_mapping`` / ``design_shape`` when given (the design/evaluation split);
- ``flank_allowance_um``: each CS flank offset along its normal into the CS material;
- ``dca``: an independent DCA CS tooth (SPEC §7) with its own coefficients ``cs_tooth``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._dca import dca_violations
from ..errors import ParameterError
from ..geometry._frozen import freeze
from ..geometry.arcspline import biarc_fit
from ..geometry.frames import polar_point, rotate_cw
from ..geometry.offset import closing_ring, offset_ring, opening_ring
from ..geometry.outline import sample_loop
from ..geometry.profile import Arc, FlexTooth, Line, Segment
from ..params import CS_KINDS, Design, Tooth
from .kinematics import check_choice

__all__ = ["CsCurve", "cs_curve", "curve_from_solve", "envelope_curve", "dca_curve", "cs_pitch_segments",
           "curve_from_pitch", "filleted", "CS_ARC_FIT_TOL_MM"]  # fmt: skip

CS_ARC_FIT_TOL_MM = 1e-5
"""The CS flank's arc spline (fillets, wire paths) is fitted within 0.01 µm of the conjugate points."""

_EPS_THETA = 1e-13


@dataclass(frozen=True, eq=False)
class CsCurve:
    """R_cs(Θ) for Θ ∈ [0, π/z] as increasing knots ``theta`` and heights ``radius`` (mm)."""

    theta: NDArray[np.float64]
    radius: NDArray[np.float64]
    flank: NDArray[np.float64]  # (K, 2) the right flank ordered by radius, mm (S2)
    r_tip: float
    r_root: float
    z: int
    settings: Mapping[str, Any] = field(default_factory=dict)
    pitch: tuple[Segment, ...] | None = None
    """The exact pitch (arcs and lines, tooth axis to tooth axis, material on the left) when the
    CS is known as one: filleted (``design.fillets``) or as made (:mod:`swgcad.manufacture`)."""

    def __post_init__(self) -> None:
        freeze(self)  # read-only arrays and settings: a result is a value

    @property
    def half_pitch(self) -> float:
        return math.pi / self.z

    def _fold(self, theta: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Reduce Θ into [0, π/z] (periodic and mirror-symmetric); returns (|Θ'|, sign)."""
        p = 2 * math.pi / self.z
        t = theta - p * np.round(theta / p)
        return np.abs(t), np.where(t < 0, -1.0, 1.0)

    @cached_property
    def _slopes(self) -> NDArray[np.float64]:
        dt = np.diff(self.theta)
        return np.diff(self.radius) / dt

    def height(self, theta: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """R_cs(Θ) and dR_cs/dΘ at any Θ (rad): piecewise linear in Θ between the knots."""
        a, sgn = self._fold(theta)
        k = np.clip(np.searchsorted(self.theta, a) - 1, 0, len(self.theta) - 2)
        slope = self._slopes[k]
        return self.radius[k] + slope * (a - self.theta[k]), sgn * slope

    def outline(self, n_arc: int = 12) -> NDArray[np.float64]:
        """One pitch of the outline, tooth axis to tooth axis, (M, 2) mm."""
        right_t = self.theta
        right_r = self.radius
        t = np.concatenate([-right_t[::-1], right_t[1:]])
        r = np.concatenate([right_r[::-1], right_r[1:]])
        return polar_point(r, t)

    def signed_gap(self, P: NDArray[np.float64]) -> NDArray[np.float64]:
        """|P| − R_cs(Θ(P)): negative in the tooth space, positive inside CS material, mm."""
        R = np.hypot(P[..., 0], P[..., 1])
        return R - self.height(np.arctan2(P[..., 0], P[..., 1]))[0]

    def offset(self, a_mm: float) -> CsCurve:
        """The whole boundary moved by ``a_mm`` along its normal into the CS material (a wider
        tooth space, the manufacturing allowance of SPEC §7; tip land and root move too, as a
        contour offset in machining does).  Vertex normals with a mitre, valid for a ≪ the
        smallest feature (µm against tenths of mm)."""
        if a_mm == 0:
            return self
        xy = polar_point(self.radius, self.theta)
        # extend by mirror at both ends so the end vertices get symmetric normals
        ext = np.vstack([xy[1:2] * [-1, 1], xy, _mirror_about(xy[-2], self.half_pitch)])
        seg = np.diff(ext, axis=0)
        L = np.linalg.norm(seg, axis=1)
        good = L > 1e-15
        tang = np.where(good[:, None], seg / np.where(good, L, 1)[:, None], 0.0)
        nrm = np.stack([-tang[:, 1], tang[:, 0]], axis=1)  # left of travel (Θ increasing): outward
        nv = nrm[:-1] + nrm[1:]
        nv /= np.maximum(np.linalg.norm(nv, axis=1, keepdims=True), 1e-300)
        cosh = np.sum(nv * nrm[1:], axis=1)
        shifted = xy + a_mm * nv / np.maximum(cosh, 0.5)[:, None]
        th = np.arctan2(shifted[:, 0], shifted[:, 1])
        R = np.hypot(shifted[:, 0], shifted[:, 1])
        th[0], th[-1] = 0.0, self.half_pitch
        # keep Θ strictly increasing: drop a vertex the offset pushed behind an earlier one
        keep = th > np.maximum.accumulate(np.r_[-np.inf, th[:-1]])
        flank = self.flank
        settings = {**self.settings, "offset_mm": a_mm}
        return CsCurve(th[keep], R[keep], flank, self.r_tip + a_mm, self.r_root + a_mm, self.z, settings)


def _mirror_about(p: NDArray[np.float64], angle: float) -> NDArray[np.float64]:
    """Mirror point ``p`` about the radial line at polar angle ``angle`` (clockwise from +Y)."""
    R, th = np.hypot(*p), np.arctan2(p[0], p[1])
    t2 = 2 * angle - th
    return polar_point(R, t2)[None]


def _curve_from_flank(flank: NDArray[np.float64], r_tip: float, r_root: float, z: int, settings) -> CsCurve:
    """Knots of R_cs(Θ) from a right flank ordered by radius (Θ falling as R rises)."""
    R = np.hypot(flank[:, 0], flank[:, 1])
    T = np.arctan2(flank[:, 0], flank[:, 1])
    half = math.pi / z
    th_top, th_tip = float(T[-1]), float(T[0])
    if not (0 < th_top < th_tip < half):
        raise ParameterError("circular spline", f"flank angles {th_top:.6g}..{th_tip:.6g} rad",
                             f"a flank inside half a CS pitch (0, {half:.6g}) rad")  # fmt: skip
    theta = [0.0, th_top - _EPS_THETA]
    radius = [max(r_root, float(R[-1]))] * 2
    theta += list(T[::-1])
    radius += list(R[::-1])
    theta += [th_tip + _EPS_THETA, half]
    radius += [min(r_tip, float(R[0])), min(r_tip, float(R[0]))]
    th = np.asarray(theta)
    if np.any(np.diff(th) <= 0):
        raise ParameterError("circular spline", "flank", "a flank whose polar angle falls strictly with radius")
    return CsCurve(th, np.asarray(radius), flank, r_tip, r_root, z, settings)


def curve_from_solve(cs) -> CsCurve:
    """R_cs(Θ) of a conjugate solve (:class:`~swgcad.meshing.conjugate.CircularSpline`), no allowance."""
    settings = {**cs.settings, "cs_definition": "envelope"}
    return _curve_from_flank(cs.flank, cs.r_tip, cs.r_root, cs.z, settings)


def envelope_curve(design: Design, cs=None) -> CsCurve:
    """The envelope CS (solved if ``cs`` is not given: under ``design_mapping`` /
    ``design_shape`` when set), offset by ``analysis.flank_allowance_um``."""
    from .conjugate import solve

    cs = solve(design) if cs is None else cs
    curve = curve_from_solve(cs)
    a = design.analysis.flank_allowance_um
    curve = curve.offset(a * 1e-3)  # positive: a wider tooth space
    return replace(curve, settings={**curve.settings, "flank_allowance_um": a})


def dca_curve(design: Design, tooth: Tooth | None = None, n: int = 1200) -> CsCurve:
    """An independent DCA CS (SPEC.md §7): the §3 construction in a CS tooth frame on the pitch
    circle r2, reflected about the pitch line (convex arc at the CS tip), tooth space s_p wide."""
    t = design.analysis.cs_tooth if tooth is None else tooth
    t = design.tooth if t is None else t
    g2 = design.gear
    # the CS tooth is the DCA tooth of thickness πm − s_p on the pitch line
    cs_tooth = Tooth(**{**t.__dict__, "pitch_thickness": math.pi - t.pitch_thickness})
    geo = design.geometry(cs_tooth)
    bad = dca_violations(geo)
    if bad:
        fname, why = bad[0]
        raise ParameterError(f"analysis.cs_tooth.{fname}", getattr(cs_tooth, fname), why)
    xy, _ = FlexTooth(geo, 0.0, g2.z_circ).points(np.linspace(0.0, geo.l3, n))
    # reflect about the pitch line (the CS tip points to the centre): R_local = r2 − (y − y_p);
    # mirror x (tooth space 0 is on the −x side of CS tooth 0) and rotate to its axis Θ = π/z2
    x, rl = -xy[:, 0], g2.r2 - (xy[:, 1] - geo.y_p)
    a0 = math.pi / g2.z_circ
    flank = rotate_cw(np.stack([x, rl], axis=-1), a0)
    R = np.hypot(flank[:, 0], flank[:, 1])
    order = np.argsort(R)
    settings = {"design": design.name, "cs_definition": "dca", "cs_tooth": dict(cs_tooth.__dict__), "n": n}
    # tip and root lands through the flank ends A and D (circles about the gear centre)
    return _curve_from_flank(flank[order], float(R.min()), float(R.max()), g2.z_circ, settings)


def cs_curve(design: Design, *, solved: Any = None) -> CsCurve:
    """The CS ``design.analysis`` says to measure against (``envelope`` or ``dca``; anything else
    is a :class:`ParameterError`), with the design's CS fillets (:func:`filleted`); ``solved``:
    the design's conjugate solve (:func:`~swgcad.meshing.conjugate.solve`), if the caller has it."""
    kind = check_choice("analysis.cs_definition", design.analysis.cs_definition, CS_KINDS)
    if kind == "dca":
        c = dca_curve(design)
        a_mm = design.analysis.flank_allowance_um
        if a_mm:
            raise ParameterError("analysis.flank_allowance_um", a_mm, "0 for the dca CS (give its own coefficients)")
        return filleted(c, design)
    if kind == "envelope":
        f = design.fillets
        if f.cs_root > 0 or f.cs_tip > 0:
            # the allowance as an exact offset of the arc-spline pitch, then the fillets
            from .conjugate import solve

            a = design.analysis.flank_allowance_um
            return filleted(
                curve_from_solve(solve(design) if solved is None else solved), design, allowance_mm=a * 1e-3
            )
        return envelope_curve(design, solved)
    raise ParameterError("analysis.cs_definition", kind, "one of " + ", ".join(map(repr, CS_KINDS)))  # pragma: no cover


# --------------------------------------------------------------------------- the exact pitch, fillets
def _polar_arc(r: float, a0: float, a1: float, label: str) -> Arc:
    p = [tuple(float(v) for v in polar_point(r, a)) for a in (a0, 0.5 * (a0 + a1), a1)]
    return Arc((0.0, 0.0), r, p[0], p[1], p[2], label)  # type: ignore[arg-type]


def _mirror_seg(s: Segment, label: str) -> Segment:
    def mx(p):
        return (-p[0], p[1])

    if isinstance(s, Line):
        return Line(mx(s.start), mx(s.end), label)
    return Arc(mx(s.center), s.radius, mx(s.start), mx(s.mid), mx(s.end), label)


def _reverse_seg(s: Segment) -> Segment:
    if isinstance(s, Line):
        return Line(s.end, s.start, s.label)
    return Arc(s.center, s.radius, s.end, s.mid, s.start, s.label)


def cs_pitch_segments(cs: CsCurve, tol_mm: float = CS_ARC_FIT_TOL_MM) -> tuple[list[Segment], float]:
    """One CS pitch as arcs and lines, tooth axis (Θ = −π/z) to tooth axis (Θ = π/z), clockwise,
    material on the left (outside): tip land, left flank, root step, root land, root step, right
    flank, tip land.  ``cs.pitch`` when the curve has one (deviation 0); else the flanks are a G1
    arc spline through ``cs.flank`` (the conjugate points).  Returns the segments and the
    spline's measured deviation from the points (mm)."""
    if cs.pitch is not None:
        return list(cs.pitch), 0.0
    F = np.asarray(cs.flank, dtype=float)  # right flank, tip → root (radius rising)
    fit = biarc_fit(F, tol=tol_mm, label="CS right flank")
    right_t2r = list(fit.segments)
    tip, top = np.asarray(right_t2r[0].start), np.asarray(right_t2r[-1].end)
    R0, R1 = float(np.hypot(*tip)), float(np.hypot(*top))
    th_tip, th_top = float(np.arctan2(tip[0], tip[1])), float(np.arctan2(top[0], top[1]))
    half = math.pi / cs.z
    r_root = max(float(cs.r_root), R1)
    left_t2r = [_mirror_seg(s, "CS left flank") for s in right_t2r]
    segs: list[Segment] = [_polar_arc(R0, -half, -th_tip, "CS tip land"), *left_t2r]
    step = r_root - R1 > 1e-6
    if step:
        segs.append(Line(left_t2r[-1].end, tuple(float(v) for v in polar_point(r_root, -th_top)), "CS root step"))  # type: ignore[arg-type]
    segs.append(_polar_arc(r_root, -th_top, th_top, "CS root land"))
    if step:
        segs.append(Line(tuple(float(v) for v in polar_point(r_root, th_top)), right_t2r[-1].end, "CS root step"))  # type: ignore[arg-type]
    segs += [_reverse_seg(s) for s in reversed(right_t2r)]
    segs.append(_polar_arc(R0, th_tip, half, "CS tip land"))
    return segs, fit.deviation_mm


def curve_from_pitch(
    pitch: list[Segment], like: CsCurve, settings: Mapping[str, Any], step_mm: float = 2e-4
) -> CsCurve:
    """R(Θ) on the right half pitch [0, π/z] through points of an exact ``pitch`` (arcs to a
    1e-8 mm chord, lines every ``step_mm``), in contour order, keeping the pitch.  Along a CS
    contour Θ never falls (lands, pocket fillets, radial steps, the flank); a radial step gets
    knots 1e-13 rad apart, as the conjugate CS does.  ``like`` gives the flank and z; the tip
    radius is the contour's at the tooth axis."""
    P = sample_loop(list(pitch), 1e-8)
    end = np.asarray(pitch[-1].end)[None]
    seg = np.diff(np.vstack([P, end]), axis=0)
    L = np.hypot(seg[:, 0], seg[:, 1])
    n = np.maximum(1, np.ceil(L / step_mm)).astype(int)
    idx = np.repeat(np.arange(len(P)), n)
    frac = (np.arange(n.sum()) - np.repeat(np.cumsum(n) - n, n)) / np.repeat(n, n)
    Q = np.vstack([P[idx] + frac[:, None] * seg[idx], end])
    th = np.arctan2(Q[:, 0], Q[:, 1])
    R = np.hypot(Q[:, 0], Q[:, 1])
    half = math.pi / like.z
    keep = (th >= 0) & (th <= half * (1 + 1e-12))
    th, R = th[keep], R[keep]
    if np.any(np.diff(th) < -1e-12):
        raise ParameterError(
            "circular spline", "pitch", "a tooth space that is a graph R(theta) (this contour turns back)"
        )
    out_t, out_r = [float(th[0])], [float(R[0])]
    for t_, r_ in zip(th[1:], R[1:]):
        if t_ <= out_t[-1]:
            if abs(r_ - out_r[-1]) < 1e-12:
                continue
            t_ = out_t[-1] + 1e-13
        out_t.append(float(t_))
        out_r.append(float(r_))
    T, Rr = np.asarray(out_t), np.asarray(out_r)
    if T[0] > 0:
        T, Rr = np.r_[0.0, T], np.r_[Rr[0], Rr]
    T[-1] = max(T[-1], half)
    tip = float(Rr[-1])  # the tooth axis lies on the tip land (moved, if the contour was offset)
    return CsCurve(T, Rr, like.flank, tip, float(Rr.max()), like.z, dict(settings), tuple(pitch))


def filleted(cs: CsCurve, design: Design, allowance_mm: float = 0.0) -> CsCurve:
    """The CS with the design's fillets (issue 13 §1): ``fillets.cs_root``·m in the root-pocket
    corners (the closing of the material: an arc tangent to the root land and to the step or the
    flank), then ``fillets.cs_tip``·m at the tip corners (the opening: an arc tangent to the tip
    land and the flank).  Exact arcs on the arc-spline pitch (:func:`cs_pitch_segments`), after
    the flank allowance ``allowance_mm`` (every CS boundary moved into the material: a wider
    tooth space) as an exact offset of that pitch.  ``cs`` must be the CS without an allowance
    (its ``flank`` is what the pitch is built from)."""
    f = design.fillets
    if not (f.cs_root > 0 or f.cs_tip > 0 or allowance_mm):
        return cs
    if cs.settings.get("offset_mm"):
        raise ParameterError("circular spline", "an offset CS", "the CS before its allowance (filleted() applies it)")
    pitch, dev = cs_pitch_segments(cs)
    m = design.m
    if allowance_mm:
        pitch = offset_ring(pitch, cs.z, -allowance_mm)
        if not pitch:
            raise ParameterError("analysis.flank_allowance_um", allowance_mm * 1e3, "an allowance that leaves CS teeth")
    if f.cs_root > 0:
        pitch = closing_ring(pitch, cs.z, f.cs_root * m)
        if not pitch:
            raise ParameterError("fillets.cs_root", f.cs_root, "a pocket fillet that leaves the tooth space open")
    if f.cs_tip > 0:
        pitch = opening_ring(pitch, cs.z, f.cs_tip * m)
        if not pitch:
            raise ParameterError("fillets.cs_tip", f.cs_tip, "a tip fillet that leaves the CS teeth")
    # a land may round away (a full-round root or tip is a real shape); the conjugate flank may not
    if not any(s_.label.startswith("CS right flank") for s_ in pitch):
        fld = "cs_tip" if f.cs_tip > 0 else "cs_root"
        val = getattr(f, fld)
        raise ParameterError(f"fillets.{fld}", val, f"a fillet that leaves the CS flank (a radius of {val * m:.4g} mm "
                             "rounds the conjugate flank away); use a smaller one")  # fmt: skip
    settings = {**cs.settings, "fillets_cs_root_mm": f.cs_root * m, "fillets_cs_tip_mm": f.cs_tip * m,
                "cs_arc_spline_deviation_um": dev * 1e3, "flank_allowance_um": allowance_mm * 1e3,
                "allowance": "exact offset of the arc-spline pitch"}  # fmt: skip
    return curve_from_pitch(pitch, cs, settings)
