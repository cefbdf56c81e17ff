"""A strain wave gear with double-circular-arc teeth, as a parametric CadQuery script.

The literal assignments below are the parameters that cadquery's ``cqgi`` exposes: ``cq-cli
--getparams`` lists them with their initial values and ``cq-cli --params "name:value;…"`` sets
them.  cqgi turns any non-empty text into True for a boolean, so the switches are 0/1 numbers,
and it drops a falsy initial value from ``--getparams``, so the WG angle is a string ("0").

The script builds the circular spline, the flexspline deformed at the WG angle and the
wave-generator cam with swgcad.  With ``as_assembly = 1`` (default) it shows one named, coloured
assembly, which is what ``cq-cli --codec step`` exports (cq-cli exports only the first object
shown); with ``as_assembly = 0`` it shows the three parts one by one, with names and colours.

CQ-editor 0.7.0 opens it and renders it (F5): each shown object becomes a named entry of its
object tree (the assembly one entry, drawn in its parts' colours).  It has no panel for the
script's parameters: edit the literals below and render again.
"""

import swgcad

# --- parameters (CQ-editor / cqgi) ---------------------------------------------------------
module_mm = 0.35  # module m
z_flex = 160  # flexspline teeth
z_circ = 162  # circular spline teeth (z_circ - z_flex even)
face_width_mm = 10.0  # tooth face width b
deflection_coeff = 1.0  # radial deflection coefficient w* (u0 = w*·m)
addendum = 0.65  # FS addendum coefficient h_a*
rho_convex = 1.4  # convex (tip) arc radius coefficient
rho_concave = 1.8  # concave (root) arc radius coefficient
line_height = 0.14  # straight segment height coefficient h_t*
profile_angle_deg = 11.0  # inclination of the straight segment
variant = "ring"  # flexspline: "ring" or "cup"
wg_angle_deg = "0"  # wave-generator angle of the assembly, deg (a string: see above)
deformed = 1  # 1: the flexspline deformed by the WG; 0: as manufactured
as_assembly = 1  # 1: one named, coloured assembly (what cq-cli exports to STEP); 0: the three parts


def _switch(name, value):
    """A 0/1 parameter (cqgi passes numbers as float); anything else is refused by name."""
    if value not in (0, 1) or isinstance(value, str):
        raise ValueError(f"{name} = {value!r} is not allowed: 0 or 1")
    return bool(value)


def _angle(value):
    try:
        return float(value)
    except ValueError:
        raise ValueError(f"wg_angle_deg = {value!r} is not allowed: a number of degrees") from None


# --- the gear --------------------------------------------------------------------------------
design = swgcad.Design(
    name="template",
    gear=swgcad.Gear(module_mm=module_mm, z_flex=int(z_flex), z_circ=int(z_circ), face_width_mm=face_width_mm),
    tooth=swgcad.Tooth(
        addendum=addendum,
        rho_convex=rho_convex,
        rho_concave=rho_concave,
        line_height=line_height,
        profile_angle_deg=profile_angle_deg,
    ),  # fmt: skip
    wave_generator=swgcad.WaveGenerator(deflection_coeff=deflection_coeff),
)
psi_deg = _angle(wg_angle_deg)
parts = swgcad.build(design, variant=variant)
flexspline = parts.deformed_fs(psi_deg) if _switch("deformed", deformed) and variant == "ring" else parts.fs

if "show_object" not in globals():  # run as a plain script: nothing to show into

    def show_object(*args, **kwargs):
        return None


if _switch("as_assembly", as_assembly):
    show_object(parts.assembly(psi_deg), name=design.name)
else:
    show_object(parts.cs, name="circular_spline", options={"color": (140, 145, 153)})
    show_object(flexspline, name="flexspline", options={"color": (51, 115, 204)})
    show_object(parts.wg_at(psi_deg), name="wave_generator", options={"color": (230, 140, 38)})
