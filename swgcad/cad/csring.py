"""One pitch of the circular spline's toothed bore, and the ring of z2 pitches: the right flank a
B-spline fitted to the conjugate points (deviation measured), the left its mirror, the tip and
root lands exact arcs.  The same pitch gives the B-rep wire, the DXF entities and the sampled
polygon of the STL and the pictures.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import CadBuildError
from ..geometry.frames import polar_angle, polar_point, rotate_cw
from ..geometry.outline import ring_pattern
from ..geometry.profile import Arc, Line, segment_tangent
from . import occ

__all__ = ["CS_FIT_TOL_MM", "CsPitch", "cs_pitch", "flank_deviation"]

CS_FIT_TOL_MM = 1e-4
"""Tolerance asked of the CS flank B-spline approximation (0.1 µm); the deviation is measured."""
ROOT_STEP_MIN_MM = 1e-6
"""Below this the radial step from the last conjugate point to the root circle is dropped (the
kernel's vertex tolerance is 1e-7 mm)."""


def _polar_arc(r: float, a0: float, a1: float, label: str) -> Arc:
    p = [tuple(float(v) for v in polar_point(r, a)) for a in (a0, 0.5 * (a0 + a1), a1)]
    return Arc((0.0, 0.0), r, p[0], p[1], p[2], label)  # type: ignore[arg-type]


@dataclass(frozen=True, eq=False)
class CsPitch:
    """One CS pitch in Θ order (clockwise, SPEC §2) from Θ = −π/z2 to π/z2.

    pieces : segments (Arc/Line) and the strings ``"left"`` / ``"right"`` for the flanks, in order
    flank : the fitted right flank (Geom_BSplineCurve), parametrised from the tip (r_a2) to the root
    z : tooth count z2
    """

    pieces: tuple[Any, ...]
    flank: Any
    z: int

    def _flank_points(self, chord_mm: float) -> NDArray[np.float64]:
        return occ.sample_curve(self.flank, chord_mm)

    def polygon(self, chord_mm: float) -> NDArray[np.float64]:
        """The whole toothed ring as one clockwise polygon (z2·N, 2) mm, chord ≤ ``chord_mm``."""
        from ..geometry.outline import sample_loop

        right = self._flank_points(chord_mm)  # tip → root
        left = right * np.array([-1.0, 1.0])  # the mirror, still tip → root
        runs = []
        for p in self.pieces:
            if p == "left":
                runs.append(left[:-1])
            elif p == "right":
                runs.append(right[::-1][:-1])  # root → tip
            else:
                runs.append(sample_loop([p], chord_mm))
        return ring_pattern(np.concatenate(runs), self.z)

    def wire(self):
        """The toothed ring as a closed clockwise wire of z2·len(pieces) edges, shared vertices."""
        return self.loop().wire()

    def loop(self):
        """The toothed ring as a clockwise :class:`~swgcad.cad.occ.Loop` (what :meth:`wire` joins)."""
        from .occ import loop

        curves, starts, rev = [], [], []
        left = occ.mirrored_x(self.flank)
        right_pts = (self.flank.StartPoint(), self.flank.EndPoint())
        tip_r, root_r = ((p.X(), p.Y()) for p in right_pts)
        for p in self.pieces:
            if p == "left":
                curves.append(left)
                starts.append((-tip_r[0], tip_r[1]))
                rev.append(False)
            elif p == "right":
                curves.append(self.flank)
                starts.append(root_r)
                rev.append(True)
            else:
                curves.append(occ.segment_curve(p))
                starts.append(p.start)
                rev.append(False)
        pts = ring_pattern(np.asarray(starts, dtype=float), self.z)
        ring, ring_rev = [], []
        for j in range(self.z):
            a = 2 * math.pi * j / self.z
            ring += [occ.rotated(c, a) if j else c for c in curves]
            ring_rev += rev
        return loop(ring, pts, ring_rev, "circular spline")

    def area_term(self) -> float:
        """½∮(x dy − y dx) over the pitch (mm²): z2 times it is the signed area of the toothed
        bore (negative: it runs clockwise).  Exact: arcs and lines in closed form, the flanks by
        Gauss–Legendre per knot span."""
        from ..geometry.outline import outline_area

        total = 0.0
        for p in self.pieces:
            if p == "left":
                total += occ.green_term(occ.mirrored_x(self.flank))
            elif p == "right":
                total += occ.green_term(self.flank, reverse=True)
            else:
                total += outline_area([p])
        return total

    def flank_bspline(self) -> tuple[int, list[float], NDArray[np.float64]]:
        """Degree, full knot vector and poles (M, 2) of the fitted right flank (non-rational)."""
        bs = self.flank
        if bs.IsRational():
            raise CadBuildError("circular spline: a rational flank B-spline is not expected here")
        poles = np.array([(bs.Pole(i).X(), bs.Pole(i).Y()) for i in range(1, bs.NbPoles() + 1)])
        knots: list[float] = []
        for i in range(1, bs.NbKnots() + 1):
            knots += [bs.Knot(i)] * bs.Multiplicity(i)
        return bs.Degree(), knots, poles

    def entities(self) -> list[tuple[str, Any]]:
        """The ring piece by piece: ("arc", Arc), ("line", Line), or ("flank", (mirrored, angle))
        — the right flank, mirrored in x for a left flank, then turned ``angle`` rad clockwise."""
        from ..geometry.outline import transform_segments

        out: list[tuple[str, Any]] = []
        for j in range(self.z):
            a = 2 * math.pi * j / self.z
            for p in self.pieces:
                if p in ("left", "right"):
                    out.append(("flank", (p == "left", a)))
                else:
                    s = transform_segments([p], lambda q, a=a: rotate_cw(q, a))[0]
                    out.append(("arc" if isinstance(s, Arc) else "line", s))
        return out


def cs_pitch(cs, tol: float = CS_FIT_TOL_MM) -> CsPitch:
    """The pitch of tooth space 0 of a conjugate solve ``cs`` (a
    :class:`~swgcad.meshing.conjugate.CircularSpline`): right flank fitted within ``tol``."""
    half = math.pi / cs.z
    fl = np.asarray(cs.flank, dtype=float)
    flank = occ.approx_bspline(fl, tol)
    tip = np.array([flank.StartPoint().X(), flank.StartPoint().Y()])
    top = np.array([flank.EndPoint().X(), flank.EndPoint().Y()])
    R0, R1 = float(np.hypot(*tip)), float(np.hypot(*top))
    th_tip, th_top = float(polar_angle(tip)), float(polar_angle(top))
    # a root step shorter than ROOT_STEP_MIN_MM is no step: the kernel would merge its two vertices
    r_root = R1 if float(cs.r_root) - R1 <= ROOT_STEP_MIN_MM else float(cs.r_root)
    pieces: list[Any] = [_polar_arc(R0, -half, -th_tip, "CS tip land"), "left"]
    if r_root > R1:
        pieces.append(Line((-float(top[0]), float(top[1])), tuple(float(v) for v in polar_point(r_root, -th_top)),  # type: ignore[arg-type]
                           "CS root step"))  # fmt: skip
    pieces.append(_polar_arc(r_root, -th_top, th_top, "CS root land"))
    if r_root > R1:
        pieces.append(Line(tuple(float(v) for v in polar_point(r_root, th_top)), (float(top[0]), float(top[1])),  # type: ignore[arg-type]
                           "CS root step"))  # fmt: skip
    pieces += ["right", _polar_arc(R0, th_tip, half, "CS tip land")]
    return CsPitch(tuple(pieces), flank, int(cs.z))


def flank_deviation(curve, points: NDArray[np.float64]) -> float:
    """Largest distance (mm) of ``points`` from a Geom curve (exact projection onto the curve)."""
    from OCP.GeomAPI import GeomAPI_ProjectPointOnCurve

    worst = 0.0
    proj = GeomAPI_ProjectPointOnCurve()
    for x, y in points:
        proj.Init(occ.pnt((x, y)), curve)
        if proj.NbPoints() == 0:
            raise CadBuildError("CS flank B-spline: a point does not project onto the fitted curve")
        worst = max(worst, proj.LowerDistance())
    return worst


def _flip(seg):
    """Mirror in x and reverse (a right-half piece becomes the left-half piece, travel kept clockwise)."""

    def mx(p):
        return (-p[0], p[1])

    if isinstance(seg, Line):
        return Line(mx(seg.end), mx(seg.start), seg.label)
    return Arc(mx(seg.center), seg.radius, mx(seg.end), mx(seg.mid), mx(seg.start), seg.label)


FILLETED_FLANK_STEP_MM = 2e-3
"""Point spacing of the filleted CS flank's interpolating B-spline (its arcs are sampled finer)."""


def filleted_pitch(cs, exact: list) -> tuple[CsPitch, float, float]:
    """The CS pitch with fillets for the B-rep.  The pitch ``exact``
    (:func:`swgcad.meshing.cs.filleted`: arcs and lines, the flank an arc spline within 0.01 µm
    of the conjugate points) gives the lands, steps and fillet arcs as they are; the flank
    between its fillets becomes one cubic B-spline through points of that arc spline with its
    end tangents, so it meets the fillets exactly G1.  Returns the pitch and the radii (mm) of
    the flank's two ends."""
    from ..geometry.outline import sample_loop

    flank_idx = [i for i, s in enumerate(exact) if s.label.startswith("CS right flank")]
    if not flank_idx:
        raise CadBuildError("circular spline: the fillets leave no flank to build")
    i0, i1 = flank_idx[0], flank_idx[-1]
    # the piece across the tooth-space axis Θ = 0: the root land, or the fillet of a full-round root
    across = [i for i in range(i0) if exact[i].start[0] <= 0.0 <= exact[i].end[0]]
    if not across:
        raise CadBuildError("circular spline: no piece of the pitch crosses the tooth-space axis")
    k = across[0]
    chain = list(exact[i0 : i1 + 1])  # root → tip, the direction of travel on the right
    pts = np.vstack([sample_loop(chain, 1e-9), np.asarray(chain[-1].end)[None]])
    # thin to about FILLETED_FLANK_STEP_MM apart (the ends kept exactly)
    keep = np.zeros(len(pts), bool)
    keep[[0, -1]] = True
    acc = 0.0
    for j in range(1, len(pts)):
        acc += float(np.hypot(*(pts[j] - pts[j - 1])))
        if acc >= FILLETED_FLANK_STEP_MM:
            keep[j], acc = True, 0.0
    pts = pts[keep][::-1]  # tip → root: the CS flank convention
    t_tip = -segment_tangent(chain[-1], at_end=True)
    t_root = -segment_tangent(chain[0])
    flank = occ.interpolate_bspline(pts, t_tip, t_root)
    pocket = list(exact[k + 1 : i0])
    after = list(exact[i1 + 1 :])
    pieces: list[Any] = [_flip(s) for s in reversed(after)] + ["left"] + [_flip(s) for s in reversed(pocket)]
    pieces += [exact[k]] + pocket + ["right"] + after
    return CsPitch(tuple(pieces), flank, int(cs.z)), float(np.hypot(*pts[0])), float(np.hypot(*pts[-1]))
