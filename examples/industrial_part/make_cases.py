#!/usr/bin/env python3
"""Writes the industrial-part compaction cases (SPEC 7.3, monograph 4.4) of this folder.

    python3 examples/industrial_part/make_cases.py            # all case files
    python3 examples/industrial_part/make_cases.py --check    # prints the mass balance only

The geometry is the reconstruction described in README.md: an axisymmetric ring R1..R4 whose
top is the die cover (R1..R2, fixed) and the upper punch (R2..R4), and whose bottom is the
two-level lower punch: raised level under R1..R2 and R3..R4, deep level (the boss, H_p high)
under R2..R3. Dimensions Cuadro 4.4, kinematics Cuadro 4.5 (rigid tools). The deformable-tool
variant (industrial_part_deformable*.json, README "Deformable tools") has the tools as linear
elastic bodies (Cuadro 4.8) driven at their far faces with Cuadro 4.6's travels. It also writes
the reduced cases repro_*.json of README.md, "Status".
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
# Initial hydrostatic stress of the fill, MPa. The monograph states only a uniform density, so
# the fill starts stress-free. (Before the powder had a relaxation time, -2 MPa of numerical
# confinement was needed to start at all: README, Status.)
PRESTRESS = 0.0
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


def convex_arcs(z_cover, z_deep, g, n=1):
    """The part's convex corners that lie in one tool body's re-entrant corner (deformable
    variant only, README "Deformable tools"): the boss bottom at R2 and R3 (lower punch), radius
    g[0], and the hub top at R1 (core rod with cover), g[1]. n facets: 1 (a chamfer) for the
    part, FACETS for the tool, whose rounded re-entrant corner then lies just outside the
    chamfer (at most 0.29 g). Powder order."""
    gb, gh = g if isinstance(g, (tuple, list)) else (g, g)
    b2 = arc(R2 + gb, z_deep + gb, gb, 180, 270, n) if gb else [[R2, z_deep]]
    b3 = arc(R3 - gb, z_deep + gb, gb, 270, 360, n) if gb else [[R3, z_deep]]
    b1 = arc(R1 + gh, z_cover - gh, gh, 90, 180, n) if gh else [[R1, z_cover]]
    return b2, b3, b1


def profile(z_cover, z_punch, z_raised, z_deep, f=0.0, g=0.0):
    """The part's outline (counter-clockwise) for given tool face levels; f: radius of the
    rounded tool corners, g: of the rounded convex part corners (0 in the rigid cases)."""
    a2, a3, ac = corner_arcs(z_cover, z_raised, f)
    b2, b3, b1 = convex_arcs(z_cover, z_deep, g)
    return ([[R1, z_raised]] + a2 + b2 + b3 + a3 +
            [[R4, z_raised], [R4, z_punch], [R2, z_punch]] + ac + b1)


def volume(z_cover, z_punch, z_raised, z_deep, c=0.0, g=0.0):
    """Revolved volume of the profile (mm^3) for given tool face levels."""
    return revolved_volume(profile(z_cover, z_punch, z_raised, z_deep, c, g))


def final_levels(stages):
    up, low = totals(stages)
    return Z_COVER, Z_PUNCH + up, Z_RAISED + low, 0.0 + low


def mass_balance(stages, c=0.0, g=0.0):
    """stages: the travels; the final levels are those of rigid tools moved by them."""
    v0 = volume(Z_COVER, Z_PUNCH, Z_RAISED, 0.0, c, g)
    zc, zp, zr, zd = final_levels(stages)
    vk = volume(zc, zp, zr, zd, c, g)
    # nominal final: overall height HO_F, top step HV_F, same cover level
    vn = volume(Z_COVER, Z_COVER + HV_F, Z_COVER + HV_F - HO_F + HP, Z_COVER + HV_F - HO_F, c, g)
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
    # Coulomb 0.1: the cylinder_compaction wall-friction law (Norton-Hoff 0.2 -> 0.1 over
    # 1 mm/s) at this process's sliding speeds of 8-48 mm/s (README, Model)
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
            "s1_exponent": 5.2, "s2": 1.0, "gamma": 0.9, "xi": 0.9,
            "relaxation_time": RELAXATION_TIME}},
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


# ---------------------------------------------------------------- deformable tools (SPEC 7.3)
# Cuadro 4.8: punches steel, die and core rod / cover hard metal (E MPa, nu, rho g/cm^3)
PUNCH_STEEL = {"type": "linear_elastic", "E": 210000.0, "nu": 0.3, "density": 7.85}
DIE_CARBIDE = {"type": "linear_elastic", "E": 461000.0, "nu": 0.25, "density": 12.9}
# Final axial forces of the rigid coarse run (README, Results: tool forces at the end), N
F_UPPER_RIGID, F_LOWER_RIGID = 505.8e3, 622.5e3
# Punch lengths behind the faces (README, "Deformable tools"): the shaft length whose uniaxial
# shortening F L / (E A) under the rigid run's final force equals Cuadro 4.6's travel
# correction (upper 1.5046 - 1.325, lower 12.371 - 12.0528 mm).
A_UPPER = math.pi * (R4 ** 2 - R2 ** 2)     # upper punch annulus R2..R4, mm^2
A_LOWER = math.pi * (R4 ** 2 - R1 ** 2)     # lower punch shaft R1..R4 below the deep level
DU_UPPER = STAGES_RIGID[2][0] - STAGES_DEFORMABLE[2][0]   # 0.1796 mm more downward travel
DU_LOWER = STAGES_DEFORMABLE[2][1] - STAGES_RIGID[2][1]   # 0.3182 mm more upward travel
L_UPPER = round(DU_UPPER * PUNCH_STEEL["E"] * A_UPPER / F_UPPER_RIGID)
L_LOWER = round(DU_LOWER * PUNCH_STEEL["E"] * A_LOWER / F_LOWER_RIGID)
R_DIE = 2 * R4           # die outer radius: wall as thick as the cavity radius
Z_DIE_BOTTOM = -20.0     # die and core rod reach 20 mm below the deep level (the lower punch
                         # stays inside the die); their bottom faces are the supports
COVER_TOP = Z_COVER + 20.0   # the die cover is 20 mm thick above its face; its top is fixed
TOOL_GROWTH, TOOL_MAX = 0.15, 6.0   # graded tool spacing: + 0.15 mm per mm, at most 6 mm
INSET = -0.05            # mm: zone edges on a tool wall are drawn this far past it (as the
                         # rigid zones); the regions count only the powder (`bodies`)


def deformable_zones(ch, g):
    """Zones 1-5 and the part at the end position of the rigid case (the deformable travels are
    meant to reach the same part). The regions count only the powder body (`bodies`), so an
    edge on a tool wall is drawn -INSET past the wall like the rigid zones, and the tool bodies
    there do not count (README, "Deformable tools"); the cuts between zones are as in the rigid
    case. No region can move with a body, so zone 5 is drawn at its end position too.
    g: the part's chamfered corners (radius)."""
    zc, zp, zr, zd = final_levels(STAGES_RIGID)
    d = INSET
    gb, gh = g
    # counter-clockwise outlines, each edge with its inward offset (d on a wall, 0 on a cut)
    # (a chamfer of radius 0 is left out: a sharp corner)
    hub = [[R1 + gh, zc], [R1, zc - gh]] if gh else [[R1, zc]]
    zone1 = offset_polygon([[R1, zr], [R2, zr], [R2, zc]] + hub, [d, 0] + [d] * (len(hub) + 1))
    zone2 = offset_polygon([[R2, zc], [R4, zc], [R4, zp], [R2, zp]], [0, d, d, d])
    zone4 = offset_polygon([[R3, zr], [R4, zr], [R4, zc], [R3, zc]], [d, d, 0, 0])
    boss = ([[R2, zd + gb], [R2 + gb, zd], [R3 - gb, zd], [R3, zd + gb]] if gb else
            [[R2, zd], [R3, zd]])
    zone5 = offset_polygon(boss + [[R3, zr], [R2, zr]], [d] * len(boss) + [0, d])
    part = profile(zc, zp, zr, zd, ch, g)
    if zp < zc + ch:
        # the cover's rounded corner reaches above the final punch face (ch > H_v): the outline
        # leaves the punch face where the rounding meets it
        k = part.index([R2, zp])
        rest = [q for q in part[k + 1:] if q[1] < zp]
        r_at = R2 - ch + math.sqrt(ch * ch - (zp - zc - ch) ** 2)
        part = part[:k] + [[r_at, zp]] + rest
    powder = ["powder"]
    return [
        {"name": "zone1", "polygon": zone1, "bodies": powder},
        {"name": "zone2", "polygon": zone2, "bodies": powder},
        {"name": "zone3", "rectangle": [R2, zr, R3, zc], "bodies": powder},
        {"name": "zone4", "polygon": zone4, "bodies": powder},
        {"name": "zone5", "polygon": zone5, "bodies": powder},
        {"name": "part", "polygon": offset_polygon(part, [d] * len(part)), "bodies": powder},
    ]


def offset_polygon(poly, dist):
    """The counter-clockwise polygon with edge k (vertex k to k + 1) moved inwards by dist[k];
    each vertex where its two moved edges meet."""
    n, out = len(poly), []
    def moved(k):
        (ax, ay), (bx, by) = poly[k % n], poly[(k + 1) % n]
        L = math.hypot(bx - ax, by - ay)
        nx, ny = -(by - ay) / L, (bx - ax) / L          # left (inward) normal
        return ax + dist[k % n] * nx, ay + dist[k % n] * ny, bx - ax, by - ay
    for k in range(n):
        px, py, ux, uy = moved(k - 1)
        qx, qy, vx, vy = moved(k)
        t = ((qx - px) * vy - (qy - py) * vx) / (ux * vy - uy * vx)
        out.append([round(px + t * ux, 9), round(py + t * uy, 9)])
    return out


def graded(x0, y0, x1, y1, smin):
    return {"segment": [x0, y0, x1, y1], "min": smin, "growth": TOOL_GROWTH, "max": TOOL_MAX}


def make_deformable_case(title, h, dt, vtu_every=10):
    """The rigid case with the die, core rod with cover and both punches as linear elastic
    particle bodies (Cuadro 4.8), driven by displacement tables on their far faces (Cuadro 4.6
    travels). Same powder, friction, contact options, Newton settings, time table and report
    layout."""
    case = make_case(title, h, STAGES_DEFORMABLE, dt, deformable=True, vtu_every=vtu_every)
    c, hw, ch = 0.02 * h, h / 3, FILLET * h
    # the part's convex corners in a tool's re-entrant corner (README): radius FILLET times the
    # tool spacing there; at the boss the wall (H_p) must also hold the raised-edge fillet ch
    gb = min(FILLET * hw, 0.8 * (HP - ch))
    g = (gb, FILLET * hw)
    sc = gb / FILLET    # lower punch spacing at the boss corners
    a2, a3, ac = corner_arcs(Z_COVER, Z_RAISED, ch)
    b2, b3, b1 = convex_arcs(Z_COVER, 0.0, g, FACETS)   # the tools' side of those corners
    case["bodies"][0]["geometry"]["polygon"] = profile(Z_COVER, Z_PUNCH, Z_RAISED, 0.0, ch, g)
    zu_top = Z_PUNCH + L_UPPER
    zl_bot = -L_LOWER
    case["materials"]["punch_steel"] = dict(PUNCH_STEEL)
    case["materials"]["die_carbide"] = dict(DIE_CARBIDE)
    tools = [
        # upper punch: annulus R2..R4 (ends 2 % of h short of the cover and the die, as the rigid
        # tool), fine at its face, coarse towards its top (the far face, driven)
        {"name": "upper_punch", "material": "punch_steel", "geometry": {
            "rectangle": [R2 + c, Z_PUNCH, R4 - c, zu_top],
            "spacing_field": graded(R2 + c, Z_PUNCH, R4 - c, Z_PUNCH, h)}},
        # lower punch: the two-level face of the rigid tool (raised R1..R2 and R3..R4, deep
        # R2..R3, rounded raised edges) on a shaft R1..R4 down to its driven bottom face
        {"name": "lower_punch", "material": "punch_steel", "geometry": {
            "polygon": [[R1 + c, zl_bot], [R4 - c, zl_bot], [R4 - c, Z_RAISED]] + a3[::-1] +
                       b3[::-1] + b2[::-1] + a2[::-1] + [[R1 + c, Z_RAISED]],
            # fine along the deep level (gb / FILLET, for its rounded re-entrant corners),
            # growing to about h at the ends of the raised levels
            "spacing_field": graded(R2, 0.0, R3, 0.0, sc)}},
        # die: ring R4..R_DIE, fine (h/3, as the rigid die) along the part of its bore that the
        # powder touches, supported at its bottom face
        {"name": "die", "material": "die_carbide", "geometry": {
            "rectangle": [R4, Z_DIE_BOTTOM, R_DIE, Z_PUNCH + 10.0],
            "spacing_field": graded(R4, Z_RAISED - h, R4, Z_PUNCH + h, hw)}},
        # core rod (on the axis, r <= R1) and die cover (r <= R2 above the cover face) as one
        # body, as the rigid case merges them; fine (h/3, as the rigid rod) along the rod face
        # the hub touches
        {"name": "core_rod_cover", "material": "die_carbide", "geometry": {
            "polygon": [[0.0, Z_DIE_BOTTOM], [R1, Z_DIE_BOTTOM]] + b1[::-1] + ac[::-1] +
                       [[R2, COVER_TOP], [0.0, COVER_TOP]],
            "spacing_field": graded(R1, Z_RAISED, R1, Z_COVER, hw)}},
    ]
    for t in tools:
        t["formulation"] = "standard"   # elastic, compressible: no locking (case-file.md)
    case["bodies"] += tools
    del case["tools"]
    tol = {"tolerance": 1e-3}
    up = [[r[0], r[2]] for r in motion(STAGES_DEFORMABLE, 0)["table"]]
    low = [[r[0], r[2]] for r in motion(STAGES_DEFORMABLE, 1)["table"]]
    # bc0..bc4 are the far-face supports: their reactions (history bcK_fy) are the tool forces
    case["boundary_conditions"] = [
        {"select": dict(body="upper_punch", segment=[R2 + c, zu_top, R4 - c, zu_top], **tol),
         "type": "displacement", "components": ["y"], "table": up},
        {"select": dict(body="lower_punch", segment=[R1 + c, zl_bot, R4 - c, zl_bot], **tol),
         "type": "displacement", "components": ["y"], "table": low},
        {"select": dict(body="die", segment=[R4, Z_DIE_BOTTOM, R_DIE, Z_DIE_BOTTOM], **tol),
         "type": "fixed", "components": ["y"]},
        {"select": dict(body="core_rod_cover", segment=[0.0, COVER_TOP, R2, COVER_TOP], **tol),
         "type": "fixed", "components": ["y"]},
        {"select": dict(body="core_rod_cover", segment=[0.0, Z_DIE_BOTTOM, R1, Z_DIE_BOTTOM],
                        **tol), "type": "fixed", "components": ["y"]},
        # the axis r = 0 of the core rod: u_r = 0
        {"select": dict(body="core_rod_cover", segment=[0.0, Z_DIE_BOTTOM, 0.0, COVER_TOP],
                        **tol), "type": "fixed", "components": ["x"]},
    ]
    # face probes: where the tool faces are (the cavity's true dimensions) and how much the
    # punches shorten (prescribed travel minus face travel)
    xm, zr_end = 0.5 * (R3 + R4), final_levels(STAGES_RIGID)[2]
    case["output"]["probes"] = [
        {"name": "upper_face_y", "quantity": "y",
         "select": {"body": "upper_punch", "nearest": [xm, Z_PUNCH]}},
        {"name": "upper_top_uy", "quantity": "uy",
         "select": {"body": "upper_punch", "nearest": [xm, zu_top]}},
        {"name": "lower_deep_face_y", "quantity": "y",
         "select": {"body": "lower_punch", "nearest": [0.5 * (R2 + R3), 0.0]}},
        {"name": "lower_raised_face_y", "quantity": "y",
         "select": {"body": "lower_punch", "nearest": [xm, Z_RAISED]}},
        {"name": "lower_bottom_uy", "quantity": "uy",
         "select": {"body": "lower_punch", "nearest": [xm, zl_bot]}},
        {"name": "cover_face_y", "quantity": "y",
         "select": {"body": "core_rod_cover", "nearest": [0.5 * (R1 + R2), Z_COVER]}},
        {"name": "die_bore_ux", "quantity": "ux",
         "select": {"body": "die", "nearest": [R4, 0.5 * (Z_COVER + zr_end)]}},
    ]
    case["regions"] = deformable_zones(ch, g)
    case["contact"]["pairs"] = [{"bodies": ["powder", t["name"]]} for t in tools]
    case["report"]["curves"][0] = {
        "y": ["bc0_fy", "bc1_fy", "bc2_fy", "bc3_fy", "bc4_fy"],
        "labels": ["upper punch (top face)", "lower punch (bottom face)", "die (bottom face)",
                   "cover (top face)", "core rod (bottom face)"],
        "title": "axial support reactions of the tools", "ylabel": "force [N]",
        "name": "tool_forces_axial"}
    case["report"]["curves"].append({
        "y": ["upper_face_y", "lower_deep_face_y", "lower_raised_face_y", "cover_face_y"],
        "title": "tool face positions", "ylabel": "z [mm]", "name": "tool_faces"})
    case["report"]["tables"][0]["title"] = ("zone mean densities [g/cm3] vs monograph, "
                                            "deformable tools (SPEC 7.3 table)")
    return case


def main():
    for label, f in (("sharp corners", 0.0), ("coarse case (fillets)", FILLET * COARSE_H),
                     ("full case (fillets)", FILLET * FULL_H)):
        print(f"-- mass balance, {label}")
        for k, v in mass_balance(STAGES_RIGID, f).items():
            print(f"   {k:24s} {v:.6g}")
    for label, h in (("coarse", COARSE_H), ("full", FULL_H)):
        ch = FILLET * h
        g = (min(FILLET * h / 3, 0.8 * (HP - ch)), FILLET * h / 3)
        mb = mass_balance(STAGES_RIGID, ch, g)
        print(f"-- mass balance, deformable {label} case (fillets and chamfers {g[0]:.3f} / "
              f"{g[1]:.3f} mm), part at the rigid end position")
        for k in ("V0_mm3", "V_end_kinematics_mm3", "rho_end_kinematics", "mass_g"):
            print(f"   {k:24s} {mb[k]:.6g}")
    print(f"deformable tools: upper punch {L_UPPER} mm, lower punch {L_LOWER} mm behind the faces")
    print(f"Cuadro 4.4 final density {RHO_F}")
    up, low = totals(STAGES_RIGID)
    print(f"punch travels: upper {up:.4f}, lower {low:.4f} mm")
    if "--check" in sys.argv:
        return
    end = sum(t for t, _ in TIMES)
    # Cuadro 4.9's stages as a time.dt table: [t_start, dt] per stage
    stage_dt, t0 = [], 0.0
    for dur, n in TIMES:
        stage_dt.append([round(t0, 10), dur / n])
        t0 += dur
    cases = {
        # full: ~4500 particles, Cuadro 4.9's 100 / 350 / 250 increments per stage. With the
        # powder's relaxation time every mesh runs to the end with the default Newton settings
        # (README, Status; before it, each needed its own accept_residual / max_iterations /
        # keep_element_state, and the full file stopped at 0.366 s)
        "industrial_part.json": make_case(
            "industrial part, rigid tools (SPEC 7.3): ~4500 particles", FULL_H, STAGES_RIGID,
            stage_dt, vtu_every=10),
        "industrial_part_coarse.json": make_case(
            "industrial part, rigid tools, coarse (SPEC 7.3)", COARSE_H, STAGES_RIGID,
            end / COARSE_INC, vtu_every=10),
        # the mesh study (README, Results): h = 1.4, 1.2 and 0.8 mm, otherwise the coarse case
        "industrial_part_medium.json": make_case(
            "industrial part, rigid tools, medium mesh h = 1.4 mm (SPEC 7.3)", 1.4, STAGES_RIGID,
            end / COARSE_INC, vtu_every=10),
        "industrial_part_h1.2.json": make_case(
            "industrial part, rigid tools, mesh h = 1.2 mm (SPEC 7.3)", 1.2, STAGES_RIGID,
            end / COARSE_INC, vtu_every=50),
        "industrial_part_h0.8.json": make_case(
            "industrial part, rigid tools, mesh h = 0.8 mm (SPEC 7.3)", 0.8, STAGES_RIGID,
            end / COARSE_INC, vtu_every=50),
        "industrial_part_deformable.json": make_deformable_case(
            "industrial part, deformable tools (SPEC 7.3, Cuadro 4.6/4.8)", FULL_H, stage_dt),
        "industrial_part_deformable_coarse.json": make_deformable_case(
            "industrial part, deformable tools, coarse (SPEC 7.3, Cuadro 4.6/4.8)", COARSE_H,
            end / COARSE_INC),
    }
    cases.update(reproducers())
    for name, case in cases.items():
        with open(os.path.join(HERE, name), "w") as f:
            json.dump(case, f, indent=1)
            f.write("\n")
        print("wrote", name)


# Duvaut-Lions relaxation time of the powder, s (docs/case-file.md, powder_cap): about 1/30 of
# the time step. It gives the loose powder under the die cover the stiffness Newton needs there;
# without it every file but the coarse ones stopped before the end (README, Status). Measured
# effect: zone densities within 0.006 (coarse) and 0.014 g/cm3 (full, against 1e-5 s), punch
# forces within 1.7 % of their peak (README, Model).
RELAXATION_TIME = 1e-4

# Radius of the rounded tool corners, in units of h, and facets per corner: each facet turns
# the outline by 30 degrees and is about h long, so the alpha shape does not bridge the powder
# corner there (README, "re-entrant corners").
FILLET = 1.9
def reproducers():
    """Reduced cases that show where the rate-independent model stops (README, "status"): only the top step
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
        # the reproducers show the rate-independent model's failure: no relaxation time (with
        # relaxation_time 1e-4 s each of them runs, README, Status)
        case["materials"]["sint_d10"].pop("relaxation_time")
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
