"""The strain wave gear as build123d shapes, each labelled with its part name and coloured.

Run as a script: shown in VS Code by ocp_vscode when it is installed (``show``), otherwise
written as STEP into ``out/template-bd/`` (one file per part, its product named after the part).

In a cqgi client (CQ-editor, ``cq-cli``) it works too: those take cadquery objects, not build123d
ones, so there it shows the same solids as cadquery shapes (the one OCP underneath both) — with
``as_assembly = 1`` (default) one named, coloured assembly of the drive (the flexspline deformed by
the WG), which is what ``cq-cli --codec step`` exports (it exports only the first object shown),
with ``as_assembly = 0`` the three parts as made.
"""

from pathlib import Path

import swgcad

module_mm = 0.35
z_flex = 160
z_circ = 162
face_width_mm = 10.0
deflection_coeff = 1.0
addendum = 0.65
rho_convex = 1.4
rho_concave = 1.8
line_height = 0.14
profile_angle_deg = 11.0
variant = "ring"
as_assembly = 1  # in a cqgi client: 1 one assembly, 0 the three parts (a 0/1 number: cqgi cannot set a bool False)
out_dir = "out/template-bd"

design = swgcad.Design(
    name="template-bd",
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
parts = swgcad.build(design, variant=variant)
shapes = parts.to_build123d()  # build123d shapes by part name
colours = {"flexspline": (51, 115, 204), "circular_spline": (140, 145, 153), "wave_generator": (230, 140, 38)}
for key, shape in shapes.items():
    shape.label = key  # the STEP product name (build123d writes "SOLID" without it)
    shape.color = tuple(c / 255 for c in colours[key])

if "show_object" in globals():  # a cqgi client: CQ-editor or cq-cli
    if as_assembly not in (0, 1):
        raise ValueError(f"as_assembly = {as_assembly!r} is not allowed: 0 or 1")
    if as_assembly:  # the drive assembled: the flexspline deformed by the WG, as in the CadQuery template
        show_object(parts.assembly(0.0), name=design.name)  # noqa: F821
    else:
        for key in shapes:
            show_object(getattr(parts, key), name=key, options={"color": colours[key]})  # noqa: F821
else:
    try:
        from ocp_vscode import show

        show(*shapes.values(), names=list(shapes))
    except ImportError:
        import build123d as bd

        Path(out_dir).mkdir(parents=True, exist_ok=True)
        for key, shape in shapes.items():
            bd.export_step(shape, str(Path(out_dir) / f"{key}.step"))
