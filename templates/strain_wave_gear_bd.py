"""The strain wave gear as build123d shapes.

Shown in VS Code with ocp_vscode when it is installed (``show``), otherwise exported as STEP into
``out/template-bd/``.  Run through cadquery's ``cqgi`` the shapes go to ``show_object``.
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
out_dir = "out/template-bd"

design = swgcad.Design(
    name="template-bd",
    gear=swgcad.Gear(module_mm=module_mm, z_flex=int(z_flex), z_circ=int(z_circ), face_width_mm=face_width_mm),
    tooth=swgcad.Tooth(addendum=addendum, rho_convex=rho_convex, rho_concave=rho_concave, line_height=line_height,
                       profile_angle_deg=profile_angle_deg),  # fmt: skip
    wave_generator=swgcad.WaveGenerator(deflection_coeff=deflection_coeff),
)
shapes = swgcad.build(design, variant=variant).to_build123d()  # build123d shapes by part name
colours = {"flexspline": (51, 115, 204), "circular_spline": (140, 145, 153), "wave_generator": (230, 140, 38)}

if "show_object" in globals():  # cqgi / CQ-editor
    for key, shape in shapes.items():
        show_object(shape, name=key, options={"color": colours[key]})  # noqa: F821
else:
    try:
        from ocp_vscode import show

        show(*shapes.values(), names=list(shapes))
    except ImportError:
        import build123d as bd

        Path(out_dir).mkdir(parents=True, exist_ok=True)
        for key, shape in shapes.items():
            bd.export_step(shape, str(Path(out_dir) / f"{key}.step"))
