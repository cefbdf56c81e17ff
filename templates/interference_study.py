"""Where does interference begin?  Sweeps the wave-generator deflection of the flexspline as it
runs (a coning cup's open end, an assembly tolerance) against the circular spline made for the
nominal deflection, and shows the CS with the flexspline at the first interfering value.
"""

import swgcad
from swgcad.check.design import check_design
from swgcad.meshing.cs import cs_curve

preset_name = "paper-optimized"
sweep_from = 1.0  # deflection factors swept (1.0 = the CS's own)
sweep_to = 1.02
steps = 5
angles = 36  # WG angles checked per value

base = swgcad.preset(preset_name)
cs = cs_curve(base)
factors = [sweep_from + (sweep_to - sweep_from) * i / max(steps - 1, 1) for i in range(int(steps))]
results = []
for f in factors:
    d = base.with_(**{"wave_generator.deflection_coeff": base.wave_generator.deflection_coeff * f})
    r = check_design(d, n_psi=int(angles), cs=cs)
    results.append((f, r.interferes, float(r.min_clearance_mm.min()) * 1e3))
first = next((f for f, bad, _ in results if bad), None)
study = {"factors": factors, "results": results, "interference_begins_at": first}

if "show_object" not in globals():

    def show_object(*args, **kwargs):
        return None

    for f, bad, c in results:
        print(f"deflection x{f:.4f}: {'INTERFERENCE' if bad else 'clear'}  (min clearance {c:+.3f} µm)")

shown = base if first is None else base.with_(**{"wave_generator.deflection_coeff": base.wave_generator.deflection_coeff * first})
show_object(swgcad.build(base).cs, name="circular_spline", options={"color": (140, 145, 153)})  # made for nominal
show_object(swgcad.build(shown).deformed_fs(0.0), name=f"flexspline_x{first or 1.0:.3f}", options={"color": (204, 51, 51)})
