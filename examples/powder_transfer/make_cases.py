# Writes powder_transfer_coarse.json and powder_transfer.json (README.md explains the model).
# Every Wp-dependent number of the case is linear in Wp; the sweep `set` entries ("a + Wp*b") are
# found by evaluating the case at two widths and checked at a third.
#     python3 make_cases.py [OUT_DIR]      (default: the folder of this script)
import json, math, os, sys

G = 0.02          # mm: tools drawn this far outside the powder outline (no crossing at t = 0)
W2 = 25.0         # half die width
T_END = 1.01
FULL_MIN, FULL_GROWTH, FULL_MAX = 0.35, 0.06, 1.1  # full resolution: graded spacing (mm, -, mm)
NB = 40   # bands of the geostatic initial stress
K0 = 0.3 / 0.7  # lateral stress ratio nu / (1 - nu) of the elastic regularisation (plane strain)

# Plane-strain reading of b1 (README, "Which b1 in plane strain"). Cuadro 4.2's b1 = 2.2 cannot
# make a cohesionless face fail in the engine's plane strain (sigma_zz carried: the least q/|p| of
# a free vertical face is sqrt(2) < 2.2), yet the monograph's powder flows into a 3 mm chamber.
# Evaluated with sigma_zz = 0 in the invariants, b1 = 2.2 yields in in-plane shear at
# t = sqrt(2 b1^2 / 9 - 1 / 3) |mean| = 0.8615 |mean|; the engine's plane strain gives
# t = b1 / sqrt(2) |mean|, so the same in-plane strength is b1 = 1.2184.
B1_LITERAL = 2.2
B1_PLANE = math.sqrt(2.0) * math.sqrt(2.0 * B1_LITERAL ** 2 / 9.0 - 1.0 / 3.0)

NF = 6  # facets of a quarter-circle punch fillet (15 deg turns: the alpha shape keeps no triangle across)
C = [math.cos(math.pi / 2 * k / NF) for k in range(NF + 1)]
S = [math.sin(math.pi / 2 * k / NF) for k in range(NF + 1)]

def fillet(wp, coarse):
    # radius: 2 x the local particle spacing at the punch corner
    return 2.0 * ((0.4 + wp / 50) if coarse else (FULL_MIN + wp / 200))

def arc(h, y, r, off):
    # powder-side fillet of the lower punch corner (h, y), from the top face to the side face,
    # offset 'off' into the punch (the punch outline is drawn G inside the powder's notch)
    cx, cy = h - r, y - r
    return [[cx + (r - off) * S[k], cy + (r - off) * C[k]] for k in range(NF + 1)]

def arc_up(h, y, r):
    # upper punch bottom corner (h - G, y): from the bottom face up to the side face
    cx, cy = h - r, y + r - G
    return [[cx + (r - G) * S[k], cy - (r - G) * C[k]] for k in range(NF + 1)]

def case(coarse, wp=10.0, full_die=False):
    h = wp / 2
    c = {}
    c["title"] = ("powder transfer, %s (SPEC 7.2): chamber transport, half model, die 50 x 100 mm, "
                  "chamber 30 mm, punches down 50 mm at 50 mm/s, b1 = %.4f (plane-strain reading of Cuadro 4.2's 2.2)"
                  % ("coarse" if coarse else "full resolution", B1_PLANE))
    # Jaumann rate: the powder under a punch carries more than its shear modulus (README).
    c["analysis"] = {"type": "plane_strain", "thickness": 1.0, "stress_rate": "jaumann"}
    c["gravity"] = [0.0, -9810.0]
    # dt = 0.25 ms for both: at 0.5 ms the coarse Wp = 5 case stopped at t = 0.52 s (README).
    c["time"] = {"scheme": "bossak", "dt": 0.00025, "end_time": T_END,
                 "rayleigh": {"mass": 10.0, "stiffness": 0.001}}
    c["newton"] = {"line_search": True}
    if coarse:
        # A converged step that moves a particle by more than h/2 is a distant Newton root (a
        # particle squirted along the symmetry wall), not motion: the punches move 0.03 h per
        # step. The full file runs to the end without it, and stopped at Wp = 3 with it (README).
        c["newton"]["max_increment_over_h"] = 0.5
    # Elements the remeshing leaves unchanged keep their state (no smoothing jump; README).
    c["remeshing"] = {"keep_element_state": True}
    if not coarse:
        # Particles crowd under the punches at the symmetry wall; two nearly coincident ones
        # made the inverted elements that stopped Wp = 3 and 5 at full resolution (README).
        c["remeshing"]["merge_distance"] = 0.2
    c["materials"] = {"sand": {"type": "powder_flow", "E": 0.1, "nu": 0.3, "density": 1.58,
                               "reference_density": 2.65, "b1": round(B1_PLANE, 4), "b2": 1e-05,
                               "s1_coefficient": 0.0075, "s1_exponent": 5.2, "s2": 1.0,
                               "gamma": 0.9, "xi": 0.9}}
    r = fillet(wp, coarse)
    geom = {"polygon": [[0.0, 70.0]] + arc(h, 70.0, r, 0.0) + [[h, 0.0], [W2, 0.0], [W2, 100.0], [0.0, 100.0]]}
    if coarse:
        geom["spacing_field"] = {"segment": [h, 20.0, h, 100.0], "min": 0.4 + wp / 50, "growth": 0.15, "max": 2.5}
    else:
        geom["spacing_field"] = {"segment": [h, 20.0, h, 100.0], "min": FULL_MIN + wp / 200, "growth": FULL_GROWTH, "max": FULL_MAX}
    c["bodies"] = [{"name": "powder", "material": "sand", "geometry": geom}]
    move = {"type": "displacement", "table": [[0.0, 0.0, 0.0], [0.02, 0.0, -0.5], [T_END, 0.0, -50.0]]}
    # Geostatic initial stress in NB horizontal bands: syy = -rho g (100 - y) at the band centre,
    # sxx = szz = K0 syy (the self-weight state of a frictionless die, so nothing settles at t = 0).
    ics = []
    for k in range(NB):
        y0, y1 = 100.0 * k / NB, 100.0 * (k + 1) / NB
        syy = -1.58e-9 * 9810.0 * (100.0 - 0.5 * (y0 + y1))
        ics.append({"select": {"body": "powder", "box": [-1.0, y0, W2 + 1.0, y1]},
                    "stress": [round(K0 * syy, 12), round(syy, 12), round(K0 * syy, 12), 0.0]})
    c["initial_conditions"] = ics
    sp = 1.0 if coarse else 0.6
    c["tools"] = [
        {"name": "die", "closed": False, "spacing": sp,
         "outline": [[W2 + G, 110.0], [W2 + G, -G], [h + G, -G]]},
        # Both punches move together, 30 mm apart, and the symmetry line holds powder only
        # between their faces: punches and symmetry wall are one rigid tool whose notch is the
        # chamber (no tool outlines cross, no junction between two tools at the chamber corners).
        {"name": "punches", "closed": True, "spacing": sp,
         "outline": [[-1.0, -60.0], [h - G, -60.0]] + arc(h, 70.0, r, G)[::-1]
                    + [[-G, 70.0 - G], [-G, 100.0 + G]] + arc_up(h, 100.0 + G, r)
                    + [[h - G, 160.0], [-1.0, 160.0]],
         "motion": move},
    ]
    c["contact"] = {"defaults": {"normal_penalty": 10.0, "tangent_penalty": 1.0,
                                 "friction": {"law": "frictionless"}},
                    "pairs": [{"bodies": ["powder", t]} for t in ["die", "punches"]]}
    c["regions"] = [{"name": "chamber", "rectangle": [-1.0, 70.0 - G, h, 100.0 + G],
                     "moves_with": "punches", "volume": h * 30.0},
                    # Diagnostic: powder behind the symmetry line (x < 0), i.e. leaked into or
                    # through the punch tool. It should stay empty.
                    {"name": "leaked", "rectangle": [-100.0, -100.0, -0.1, 300.0]}]
    c["layers"] = {"body": "powder", "direction": "y", "count": 20}
    groups = []
    for k in range(1, 7):
        groups.append({"name": "zone%d" % k,
                       "select": {"box": [-1.0, 70.0, h, 100.0], "groups": ["layer%d" % (21 - k)]},
                       "track": ["chamber"]})
    groups.append({"name": "total", "select": {"groups": ["zone%d" % k for k in range(1, 7)]},
                   "track": ["chamber"]})
    c["groups"] = groups
    c["output"] = {"vtu": True, "every": 50 if coarse else 100, "progress": True}
    c["sweep"] = {"name": "punch_width", "variable": "Wp", "values": [3, 5, 10, 20, 30], "set": {}}
    IT = ["zone%d_in_chamber" % k for k in range(1, 7)] + ["total_in_chamber"]
    c["report"] = {
        "snapshots": {"times": [0.0, 0.25, 0.5, 0.75, T_END], "fields": ["group", "density"]},
        "curves": [
            {"title": "transfer index IT per zone (mass of zone k in the chamber / its t = 0 mass)",
             "name": "transfer_index", "y": IT, "labels": ["zone %d" % k for k in range(1, 7)] + ["total"],
             "ylabel": "IT"},
            {"title": "zone-7 inflow (outside material in the chamber / initial chamber mass)",
             "name": "zone7_inflow", "y": "others_in_chamber", "ylabel": "inflow / M0"},
            {"title": "chamber mean density", "name": "chamber_density", "y": "chamber_mean_density",
             "ylabel": "g/cm^3"},
        ],
        "sweep_plots": [
            {"y": "total_in_chamber", "label": "PFEM", "ylabel": "final total IT",
             "band_label": "issue 5 bands (SPEC 7.2)",
             "bands": [{"x": 3, "max": 0.15}, {"x": 10, "min": 0.35, "max": 0.70},
                       {"x": 20, "min": 0.80}, {"x": 30, "min": 0.80}]},
            {"y": "others_in_chamber", "label": "PFEM", "ylabel": "final zone-7 inflow / M0",
             "band_label": "monograph fig. 4.26 (read off, +-0.1)",
             "bands": [{"x": 3, "min": 0.9, "max": 1.1}, {"x": 5, "min": 0.5, "max": 0.7},
                       {"x": 10, "min": 0.35, "max": 0.55}, {"x": 20, "min": 0.0, "max": 0.2},
                       {"x": 30, "min": 0.0, "max": 0.2}]},
            {"y": "chamber_mean_density", "label": "PFEM", "ylabel": "final chamber density [g/cm^3]",
             "band_label": "monograph fig. 4.29 (read off, +-0.03)",
             "bands": [{"x": x, "min": round(r - 0.03, 3), "max": round(r + 0.03, 3)}
                       for x, r in [(3, 1.28), (5, 1.38), (10, 1.46), (20, 1.50), (30, 1.58)]]},
        ],
        "tables": [
            {"title": "final total IT (SPEC 7.2: 3 mm ~ 0, 5-10 mm ~ 40-55 %, 20-30 mm ~ 90-95 %)",
             "rows": [{"label": "Wp = %d" % x, "column": "total_in_chamber", "reference": r, "x": x}
                      for x, r in [(5, 0.40), (10, 0.55), (20, 0.90), (30, 0.95)]]
                     + [{"label": "Wp = 3 (reference ~ 0)", "column": "total_in_chamber", "x": 3}]},
            {"title": "final zone-7 inflow / initial chamber mass (SPEC 7.2)",
             "rows": [{"label": "Wp = %d" % x, "column": "others_in_chamber", "reference": r, "x": x}
                      for x, r in [(3, 1.0), (5, 0.60), (10, 0.45), (20, 0.10), (30, 0.10)]]},
            {"title": "final chamber mean density, g/cm^3 (SPEC 7.2)",
             "rows": [{"label": "Wp = %d" % x, "column": "chamber_mean_density", "reference": r, "x": x}
                      for x, r in [(3, 1.28), (5, 1.38), (10, 1.46), (20, 1.50), (30, 1.58)]]},
        ],
    }
    return to_full_die(c, coarse, wp) if full_die else c

def mirror(pts):
    return [[-x, y] for x, y in pts]

def to_full_die(c, coarse, wp):
    # The whole die, x in [-25, 25], with no symmetry wall: separate upper and lower punches with
    # flat faces over the chamber. The half model's only concave tool corner, where the punch face
    # meets the symmetry wall, is where its failing runs stopped (README).
    h = wp / 2
    r = fillet(wp, coarse)
    right_arc = arc(h, 70.0, r, 0.0)                      # powder, lower punch corner: top -> side
    c["title"] = c["title"].replace("half model", "full die (no symmetry wall)")
    geom = c["bodies"][0]["geometry"]
    geom["polygon"] = (right_arc + [[h, 0.0], [W2, 0.0], [W2, 100.0], [-W2, 100.0], [-W2, 0.0], [-h, 0.0]]
                       + mirror(right_arc)[::-1])
    # Fine along both chamber sides, down to the die bottom: the slot of the lower punch is only
    # Wp wide, and coarse particles there would bridge it.
    field = geom["spacing_field"]
    del field["segment"]
    field["segments"] = [[h, 0.0, h, 100.0], [-h, 0.0, -h, 100.0]]
    die, punches = c["tools"]
    move = punches["motion"]
    ra = arc(h, 70.0, r, G)                               # lower punch outline: top -> side
    ru = arc_up(h, 100.0 + G, r)                          # upper punch outline: bottom -> side
    c["tools"] = [
        die,
        {"name": "die_left", "closed": False, "spacing": die["spacing"], "outline": mirror(die["outline"])[::-1]},
        {"name": "lower_punch", "closed": True, "spacing": die["spacing"], "motion": move,
         "outline": [[-h + G, -60.0], [h - G, -60.0]] + ra[::-1] + mirror(ra)},
        {"name": "upper_punch", "closed": True, "spacing": die["spacing"], "motion": json.loads(json.dumps(move)),
         "outline": mirror(ru)[::-1] + ru + [[h - G, 160.0], [-h + G, 160.0]]},
    ]
    c["contact"]["pairs"] = [{"bodies": ["powder", t]} for t in ["die", "die_left", "lower_punch", "upper_punch"]]
    c["regions"] = [{"name": "chamber", "rectangle": [-h, 70.0 - G, h, 100.0 + G],
                     "moves_with": "upper_punch", "volume": wp * 30.0},
                    # Kept so that the history has the half model's columns; nothing can get there.
                    {"name": "leaked", "rectangle": [-100.0, -100.0, -99.0, 300.0]}]
    for g in c["groups"]:
        if "box" in g["select"]:
            g["select"]["box"] = [-h, 70.0, h, 100.0]
    for ic in c["initial_conditions"]:
        ic["select"]["box"][0] = -W2 - 1.0
    return c

def leaves(j, p=""):
    if isinstance(j, dict):
        for k, v in j.items(): yield from leaves(v, p + "/" + k)
    elif isinstance(j, list):
        for k, v in enumerate(j): yield from leaves(v, p + "/" + str(k))
    else:
        yield p, j

def fmtn(x):
    x = round(x, 9)
    return repr(int(x)) if x == int(x) else repr(x)

def with_sweep(coarse, full_die=False):
    # Every number of the case is linear in Wp: a + b Wp from two evaluations, checked on a third.
    c10, c20 = case(coarse, 10.0, full_die), case(coarse, 20.0, full_die)
    c3 = dict(leaves(case(coarse, 3.0, full_die)))
    v20 = dict(leaves(c20))
    sets = {}
    for p, v in leaves(c10):
        if p.startswith("/title") or p.startswith("/report") or p.startswith("/sweep"): continue
        if isinstance(v, (int, float)) and not isinstance(v, bool) and v != v20[p]:
            b = (v20[p] - v) / 10.0
            a = v - 10.0 * b
            assert abs(a + 3.0 * b - c3[p]) < 1e-9, p
            if abs(b) < 1e-12: continue
            ea = fmtn(a); eb = fmtn(b)
            expr = ("Wp*%s" % eb) if ea == "0" else ("%s + Wp*%s" % (ea, eb) if b > 0 else "%s - Wp*%s" % (ea, fmtn(-b)))
            if eb == "0.5" and ea == "0": expr = "Wp/2"
            sets[p] = expr
    c10["sweep"]["set"] = sets
    return c10

def b1_literal_variant(c):
    # Cuadro 4.2's b1 as printed, for comparison (README: narrow chambers stay empty with it).
    c["title"] = c["title"].split(", b1 = ")[0] + ", b1 = 2.2 as printed in Cuadro 4.2 (not the plane-strain reading)"
    c["materials"]["sand"]["b1"] = B1_LITERAL
    return c

out = sys.argv[1] if len(sys.argv) > 1 else os.path.dirname(os.path.abspath(__file__))
for coarse, full_die, name, edit in [(True, False, "powder_transfer_coarse.json", None),
                                     (False, False, "powder_transfer.json", None),
                                     (True, False, "powder_transfer_coarse_b1_2.2.json", b1_literal_variant),
                                     (True, True, "powder_transfer_coarse_full_die.json", None)]:
    c = with_sweep(coarse, full_die)
    if edit: c = edit(c)
    with open(out + "/" + name, "w") as f:
        json.dump(c, f, indent=1)
        f.write("\n")
