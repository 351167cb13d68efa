#!/usr/bin/env python3
"""Writes the industrial-part compaction cases (SPEC 7.3, monograph 4.4) of this folder.

    python3 examples/industrial_part/make_cases.py            # all case files
    python3 examples/industrial_part/make_cases.py --check    # prints the mass balance only

The geometry is the reconstruction described in README.md: an axisymmetric ring R1..R4 whose
top is the die cover (R1..R2, fixed) and the upper punch (R2..R4), and whose bottom is the
two-level lower punch: raised level under R1..R2 and R3..R4, deep level (the boss, H_p high)
under R2..R3. Dimensions Cuadro 4.4, kinematics Cuadro 4.5 (rigid tools; Cuadro 4.6's
deformable-tool stages are listed for the variant not written yet). It also writes the reduced
cases repro_*.json of README.md, "Status".
"""
import json
import math
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))

# Cuadro 4.4 (mm, g/cm^3)
R1, R2, R3, R4 = 3.34, 9.08, 18.04, 27.8
HO0, HV0, HP = 66.2, 6.35, 3.5          # initial overall height, top step, bottom step
HO_F, HV_F = 32.7, 2.925                # nominal final
RHO0, RHO_F = 3.2655, 6.86

# Cuadro 4.5 (rigid) and 4.6 (deformable): displacement of each stage, upper / lower punch
STAGES_RIGID = [(-2.1, 0.0), (0.0, 17.9292), (-1.325, 12.0528)]
STAGES_DEFORMABLE = [(-2.1, 0.0), (0.0, 17.9292), (-1.5046, 12.371)]
# Cuadro 4.9: duration and increments of each stage
TIMES = [(0.25, 100), (1.16, 350), (0.25, 250)]

FACETS = 3   # facets per rounded tool corner (see FILLET)
MU = 0.1     # powder-tool Coulomb friction (README, Model)
PRESTRESS = -2.0   # MPa, initial hydrostatic stress of the fill (README, numerical confinement)
MAX_CUTBACKS = 14  # time.max_cutbacks: smallest step dt / 2^14

# Initial coordinates (r, z): deep lower-punch level at z = 0.
Z_RAISED = HP                      # raised lower-punch level (under R1..R2 and R3..R4)
Z_COVER = HO0 - HV0                # die cover face (fixed) over R1..R2
Z_PUNCH = HO0                      # upper punch face over R2..R4


def totals(stages):
    up = sum(s[0] for s in stages)
    low = sum(s[1] for s in stages)
    return up, low


def revolved_volume(poly):
    """2 pi * first moment of area about the axis (Pappus), mm^3."""
    s = 0.0
    for (x0, y0), (x1, y1) in zip(poly, poly[1:] + poly[:1]):
        s += (x0 + x1) * (x0 * y1 - x1 * y0)
    return 2 * math.pi * s / 6


def arc(cx, cy, r, phi0, phi1, n=FACETS):
    """n facets of a circular arc, from angle phi0 to phi1 (degrees), end points included."""
    return [[cx + r * math.cos(math.radians(phi0 + (phi1 - phi0) * k / n)),
             cy + r * math.sin(math.radians(phi0 + (phi1 - phi0) * k / n))] for k in range(n + 1)]


def corner_arcs(z_cover, z_raised, f):
    """The three tool corners that point into the powder, rounded with radius f (README): the
    lower punch's raised levels at R2 and R3, and the die cover at R2. Powder (counter-clockwise)
    order."""
    if f == 0:
        return [[R2, z_raised]], [[R3, z_raised]], [[R2, z_cover]]
    return (arc(R2 - f, z_raised - f, f, 90, 0), arc(R3 + f, z_raised - f, f, 180, 90),
            arc(R2 - f, z_cover + f, f, 0, -90))


def profile(z_cover, z_punch, z_raised, z_deep, f=0.0):
    """The part's outline (counter-clockwise) for given tool face levels."""
    a2, a3, ac = corner_arcs(z_cover, z_raised, f)
    return ([[R1, z_raised]] + a2 + [[R2, z_deep], [R3, z_deep]] + a3 +
            [[R4, z_raised], [R4, z_punch], [R2, z_punch]] + ac + [[R1, z_cover]])


def volume(z_cover, z_punch, z_raised, z_deep, c=0.0):
    """Revolved volume of the profile (mm^3) for given tool face levels."""
    return revolved_volume(profile(z_cover, z_punch, z_raised, z_deep, c))


def final_levels(stages):
    up, low = totals(stages)
    return Z_COVER, Z_PUNCH + up, Z_RAISED + low, 0.0 + low


def mass_balance(stages, c=0.0):
    v0 = volume(Z_COVER, Z_PUNCH, Z_RAISED, 0.0, c)
    zc, zp, zr, zd = final_levels(stages)
    vk = volume(zc, zp, zr, zd, c)
    # nominal final: overall height HO_F, top step HV_F, same cover level
    vn = volume(Z_COVER, Z_COVER + HV_F, Z_COVER + HV_F - HO_F + HP, Z_COVER + HV_F - HO_F, c)
    return {
        "V0_mm3": v0, "V_end_kinematics_mm3": vk, "V_nominal_final_mm3": vn,
        "H_o_end": zp - zd, "H_v_end": zp - zc, "H_p_end": zr - zd,
        "rho_end_kinematics": RHO0 * v0 / vk, "rho_nominal_final": RHO0 * v0 / vn,
        "mass_g": RHO0 * v0 / 1000.0,
    }


def motion(stages, which, t0=0.0):
    rows = [[t0, 0.0, 0.0]]
    t, u = t0, 0.0
    for (dur, _), st in zip(TIMES, stages):
        t += dur
        u += st[which]
        rows.append([round(t, 10), 0.0, round(u, 10)])
    return {"type": "displacement", "table": rows}


def powder_outline(c):
    return profile(Z_COVER, Z_PUNCH, Z_RAISED, 0.0, c)


def zones(stages, ch):
    """Zones 1-5 of the final part (README): regions at the final tool positions."""
    zc, zp, zr, zd = final_levels(stages)
    e = 0.05  # mm, drawn past the cavity walls so particles at the walls count (case-file.md)
    return [
        # zone 1: the hub, R1..R2, bottom (raised level) to the die cover
        {"name": "zone1", "rectangle": [R1 - e, zr - e, R2, zc + e]},
        # zone 2: the top rim above the die-cover plane, R2..R4 (H_v high); it shrinks with the
        # upper punch travel, so it cannot move rigidly with a tool: drawn at the end position
        {"name": "zone2", "rectangle": [R2, zc, R4 + e, zp + e]},
        # zone 3: the middle ring R2..R3 between the raised-level plane and the cover plane
        {"name": "zone3", "rectangle": [R2, zr, R3, zc]},
        # zone 4: the outer ring R3..R4 between the raised-level plane and the cover plane
        {"name": "zone4", "rectangle": [R3, zr - e, R4 + e, zc]},
        # zone 5: the boss under R2..R3, between the deep and raised levels (H_p high). Its
        # shape is fixed relative to the lower punch: drawn at t = 0 and moved with it.
        {"name": "zone5", "rectangle": [R2, -e, R3, Z_RAISED], "moves_with": "lower_punch"},
        # the whole part at its end position (global mean density)
        {"name": "part", "polygon": part_polygon(zc, zp, zr, zd, e),
         "volume": volume(zc, zp, zr, zd, ch)},
    ]


def part_polygon(zc, zp, zr, zd, e):
    return [[R1 - e, zr - e], [R2 + e, zr - e], [R2 + e, zd - e], [R3 - e, zd - e],
            [R3 - e, zr - e], [R4 + e, zr - e], [R4 + e, zp + e], [R2 - e, zp + e],
            [R2 - e, zc + e], [R1 - e, zc + e]]


def make_case(title, h, stages, dt, deformable=False, vtu_every=10, png=False, merged=True,
              prestress=PRESTRESS):
    """merged: the core rod and the die cover (both fixed) as one tool outline (README: the
    corner node between two separate fixed tools collapsed); prestress: initial hydrostatic
    stress of the powder, MPa (README: numerical confinement)."""
    end = sum(t for t, _ in TIMES)
    c = 0.02 * h          # punch ends stop 2 % of h short of the walls they slide along
    hw = h / 3            # walls finer than the powder (validation.cylinder_compaction)
    ch = FILLET * h       # radius of the tool corners that point into the powder (README)
    a2, a3, ac = corner_arcs(Z_COVER, Z_RAISED, ch)
    # Coulomb 0.1: the cylinder_compaction wall-friction law (Norton-Hoff 0.2 -> 0.1 over 1 mm/s)
    # at the sliding speeds of this process (8-48 mm/s), where it exceeds 0.1 by < 3e-5 (README)
    friction = {"law": "coulomb", "mu": MU}
    case = {
        "title": title,
        "analysis": {"type": "axisymmetric"},
        "time": {"scheme": "quasi_static", "dt": dt, "end_time": round(end, 10),
                 "predictor": "previous"},
        "newton": {"line_search": True},
        "materials": {"sint_d10": {
            "type": "powder_cap", "density": RHO0, "reference_density": 7.85,
            "E": 20000.0, "nu": 0.3, "b1": 2.2, "b2": 1e-5, "s1_coefficient": 0.0075,
            "s1_exponent": 5.2, "s2": 1.0, "gamma": 0.9, "xi": 0.9}},
        "bodies": [{"name": "powder", "material": "sint_d10", "formulation": "standard",
                    "geometry": {"polygon": powder_outline(ch), "spacing": h,
                                 "fill": "regular"}}],
        # Tool material on the LEFT of each open outline (docs/case-file.md).
        "tools": [
            {"name": "upper_punch", "closed": False, "spacing": h,
             "outline": [[R2 + c, Z_PUNCH], [R4 - c, Z_PUNCH]],
             "motion": motion(stages, 0)},
            {"name": "lower_punch", "closed": False, "spacing": h,
             "outline": [[R4 - c, Z_RAISED]] + a3[::-1] + [[R3, 0.0], [R2, 0.0]] + a2[::-1] +
                        [[R1 + c, Z_RAISED]],
             "motion": motion(stages, 1)},
            {"name": "die", "closed": False, "spacing": hw,
             "outline": [[R4, Z_PUNCH + 2 * h], [R4, -h]]},
        ] + ([
            # core rod up to the cover face, then the cover face and its vertical side at R2
            {"name": "core_rod_cover", "closed": False, "spacing": hw,
             "outline": [[R1, -h], [R1, Z_COVER]] + ac[::-1] + [[R2, Z_PUNCH + 2 * h]]},
        ] if merged else [
            {"name": "core_rod", "closed": False, "spacing": hw,
             "outline": [[R1, -h], [R1, Z_COVER + 2 * h]]},
            {"name": "die_cover", "closed": False, "spacing": hw,
             "outline": [[R1 + c, Z_COVER]] + ac[::-1] + [[R2, Z_PUNCH + 2 * h]]},
        ]),
        "contact": {
            "defaults": {"normal_penalty": 1e5, "shrink_factor": 0.25, "friction": friction},
            "pairs": []},
        "regions": zones(stages, ch),
        "output": {"every": vtu_every, "vtu": True,
                   "png": {"field": "density", "range": [3.0, 7.5]} if png else False},
    }
    case["contact"]["pairs"] = [{"bodies": ["powder", t["name"]]} for t in case["tools"]]
    if prestress:
        case["initial_conditions"] = [{"select": {"body": "powder"},
                                       "stress": [prestress, prestress, prestress, 0.0]}]
    case["time"]["max_cutbacks"] = MAX_CUTBACKS
    # reference zone densities (Cuadro 4.10 / 4.11) for the report table
    ref = [6.78, 6.83, 6.81, 6.84, 6.86] if not deformable else [6.74, 6.84, 6.77, 6.84, 6.87]
    exp = [6.57, 6.89, 6.73, 6.86, 6.95]
    rows = []
    for k in range(5):
        rows.append({"label": f"zone {k+1} (experiment {exp[k]})",
                     "column": f"zone{k+1}_mean_density", "reference": ref[k]})
    rows.append({"label": "whole part (monograph 6.85 rigid / 6.853 deformable)",
                 "column": "part_mean_density", "reference": 6.85 if not deformable else 6.853})
    case["report"] = {
        "curves": [
            {"y": [t["name"] + "_fy" for t in case["tools"]],
             "title": "axial tool forces on the powder", "ylabel": "force [N]",
             "name": "tool_forces_axial"},
            {"y": ["zone1_mean_density", "zone2_mean_density", "zone3_mean_density",
                   "zone4_mean_density", "zone5_mean_density", "part_mean_density"],
             "title": "zone mean densities (zone regions are at the final part position)",
             "ylabel": "density [g/cm3]", "name": "zone_densities"}],
        "snapshots": {"times": [0.0, 0.25, 1.41, 1.66], "fields": ["density"],
                      "ranges": {"density": [3.0, 7.5]}},
        "tables": [{"title": "zone mean densities [g/cm3] vs monograph (Cuadro 4.10/4.11)",
                    "rows": rows}]}
    return case


def main():
    for label, f in (("sharp corners", 0.0), ("coarse case (fillets)", FILLET * COARSE_H),
                     ("full case (fillets)", FILLET * FULL_H)):
        print(f"-- mass balance, {label}")
        for k, v in mass_balance(STAGES_RIGID, f).items():
            print(f"   {k:24s} {v:.6g}")
    print(f"Cuadro 4.4 final density {RHO_F}")
    up, low = totals(STAGES_RIGID)
    print(f"punch travels: upper {up:.4f}, lower {low:.4f} mm")
    if "--check" in sys.argv:
        return
    n_inc = sum(n for _, n in TIMES)
    end = sum(t for t, _ in TIMES)
    cases = {
        # full: ~4500 particles; one dt (the engine has one time step per case): the 700
        # increments of Cuadro 4.9 spread evenly over the 1.66 s
        "industrial_part.json": make_case(
            "industrial part, rigid tools (SPEC 7.3): ~4500 particles", FULL_H, STAGES_RIGID,
            end / n_inc, vtu_every=10),
        "industrial_part_coarse.json": make_case(
            "industrial part, rigid tools, coarse (SPEC 7.3)", COARSE_H, STAGES_RIGID,
            end / COARSE_INC, vtu_every=10),
    }
    cases.update(reproducers())
    for name, case in cases.items():
        with open(os.path.join(HERE, name), "w") as f:
            json.dump(case, f, indent=1)
            f.write("\n")
        print("wrote", name)


# Radius of the rounded tool corners, in units of h, and facets per corner: each facet turns
# the outline by 30 degrees and is about h long, so the alpha shape does not bridge the powder
# corner there (README, "re-entrant corners").
FILLET = 1.9
def reproducers():
    """Two reduced cases that show where the engine stops (README, "status"): only the top step
    (die cover, flat lower punch) or only the bottom step (boss, flat upper punch), coarse."""
    h, out = COARSE_H, {}
    ch, c = FILLET * h, 0.02 * h
    for name, cover in (("repro_cover_step.json", True), ("repro_boss_step.json", False)):
        case = make_case("reduced industrial part: " + ("die-cover step only" if cover
                         else "bottom boss only"), h, STAGES_RIGID, 0.01, merged=False,
                         prestress=0.0)
        case["time"].pop("max_cutbacks")
        a2, a3, ac = corner_arcs(Z_COVER, Z_RAISED, ch)
        tools = {t["name"]: t for t in case["tools"]}
        if cover:
            poly = [[R1, 0.0], [R4, 0.0], [R4, Z_PUNCH], [R2, Z_PUNCH]] + ac + [[R1, Z_COVER]]
            tools["lower_punch"]["outline"] = [[R4 - c, 0.0], [R1 + c, 0.0]]
            case["time"]["end_time"] = 0.05
        else:
            poly = [[R1, Z_RAISED]] + a2 + [[R2, 0.0], [R3, 0.0]] + a3 + [
                [R4, Z_RAISED], [R4, Z_PUNCH], [R1, Z_PUNCH]]
            tools["upper_punch"]["outline"] = [[R1 + c, Z_PUNCH], [R4 - c, Z_PUNCH]]
            tools["core_rod"]["outline"] = [[R1, -h], [R1, Z_PUNCH + 2 * h]]
            del tools["die_cover"]
            case["time"]["end_time"] = 0.3
        case["bodies"][0]["geometry"]["polygon"] = poly
        case["tools"] = list(tools.values())
        case["contact"]["pairs"] = [p for p in case["contact"]["pairs"] if p["bodies"][1] in tools]
        for k in ("regions", "report"):
            case.pop(k)
        case["output"] = {"vtu": False, "progress": False}
        out[name] = case
    # the smallest failing case: a plain ring (no steps) whose top is split between the fixed
    # die cover (R1..R2) and the upper punch (R2..R4) at the same level; with one punch over
    # R1..R4 the same ring runs
    case = json.loads(json.dumps(out["repro_cover_step.json"]))
    case["title"] = "reduced industrial part: flat ring, top split between cover and punch"
    case["bodies"][0]["geometry"]["polygon"] = [[R1, 0.0], [R4, 0.0], [R4, Z_PUNCH], [R1, Z_PUNCH]]
    for t in case["tools"]:
        if t["name"] == "die_cover":
            t["outline"] = [[R1 + c, Z_PUNCH], [R2, Z_PUNCH]]
        if t["name"] == "core_rod":
            t["outline"] = [[R1, -h], [R1, Z_PUNCH + 2 * h]]
    out["repro_split_top.json"] = case
    # without contact: a 10 x 10 mm plane-strain block of the same powder on rollers, whose top
    # is held on the left half and pushed down 1 mm in 1 s on the right half (Dirichlet only)
    mat = dict(out["repro_split_top.json"]["materials"]["sint_d10"])
    out["repro_half_punch_block.json"] = {
        "title": "powder_cap block, half of the top held, half pushed (no contact)",
        "analysis": {"type": "plane_strain"},
        "time": {"dt": 0.01, "end_time": 0.1},
        "newton": {"line_search": True},
        "materials": {"powder": mat},
        "bodies": [{"name": "block", "material": "powder",
                    "geometry": {"rectangle": [0, 0, 10, 10], "spacing": 1.0}}],
        "boundary_conditions": [
            {"select": {"segment": [0, 0, 10, 0]}, "type": "fixed", "components": ["y"]},
            {"select": {"segment": [0, 0, 0, 10]}, "type": "fixed", "components": ["x"]},
            {"select": {"segment": [10, 0, 10, 10]}, "type": "fixed", "components": ["x"]},
            {"select": {"box": [-0.01, 9.99, 4.99, 10.01]}, "type": "fixed", "components": ["y"]},
            {"select": {"box": [5.01, 9.99, 10.01, 10.01]}, "type": "displacement",
             "components": ["y"], "table": [[0, 0], [1, -1.0]]}],
        "output": {"vtu": False, "progress": False}}
    return out


COARSE_H = 1.6
FULL_H = 0.58
COARSE_INC = 166

if __name__ == "__main__":
    main()
