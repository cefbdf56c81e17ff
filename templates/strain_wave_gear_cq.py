"""A strain wave gear with double-circular-arc teeth, as a parametric CadQuery script.

Open it in CQ-editor: the literal assignments below are the parameters it (and cadquery's
``cqgi`` / ``cq-cli``) exposes.  The script builds the circular spline, the flexspline deformed at
the WG angle and the wave-generator cam with swgcad, and shows them with names and colours.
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
wg_angle_deg = 0.0  # wave-generator angle of the assembly
deformed = True  # show the flexspline deformed by the WG (False: as manufactured)
as_assembly = False  # one named, coloured assembly (what cq-cli exports to STEP) instead of three parts

# --- the gear --------------------------------------------------------------------------------
design = swgcad.Design(
    name="template",
    gear=swgcad.Gear(module_mm=module_mm, z_flex=int(z_flex), z_circ=int(z_circ), face_width_mm=face_width_mm),
    tooth=swgcad.Tooth(addendum=addendum, rho_convex=rho_convex, rho_concave=rho_concave, line_height=line_height,
                       profile_angle_deg=profile_angle_deg),  # fmt: skip
    wave_generator=swgcad.WaveGenerator(deflection_coeff=deflection_coeff),
)
parts = swgcad.build(design, variant=variant)
flexspline = parts.deformed_fs(wg_angle_deg) if deformed and variant == "ring" else parts.fs

if "show_object" not in globals():  # run as a plain script: nothing to show into

    def show_object(*args, **kwargs):
        return None


if as_assembly:
    show_object(parts.assembly(wg_angle_deg), name=design.name)
else:
    show_object(parts.cs, name="circular_spline", options={"color": (140, 145, 153)})
    show_object(flexspline, name="flexspline", options={"color": (51, 115, 204)})
    show_object(parts.wg_at(wg_angle_deg), name="wave_generator", options={"color": (230, 140, 38)})
