#!/usr/bin/env bash
# Runs the validation suite and writes docs/validation.md from the figures the tests measured
# (each test writes build/validation/<case>/*.md: measured value, reference, tolerance), with the
# computed-vs-reference curves drawn by `pfem plot` from the specs in docs/validation/plots/.
# Usage: scripts/validation_report.sh [--no-run]
#
# Figures (see "Report figures" in docs/plotting.md):
#  - docs/validation/plots/<case>.json or <case>_<n>.json is a `pfem plot` spec; <case> is the
#    longest validation case name the file name starts with. Its relative "file" entries name CSVs
#    of build/validation/<case>/.
#  - Each spec is copied into a temporary folder next to links to those CSVs (pfem resolves a
#    relative "file" against the spec's folder), plotted to docs/validation/img/<spec>.png and
#    embedded under the "## validation.<case>" heading. Nothing is written into build/.
#  - A "file" that does not exist under that name is a derived table, named
#    <stem><op><op>...csv, made from <stem>.csv by these operations (filters first, then the
#    thinning, then the added columns, which see only the rows kept):
#      @COL=VALUE           keeps the rows whose COL equals VALUE (as text, or numerically);
#      @COL<VALUE, @COL>VALUE, @COL<=VALUE, @COL>=VALUE   numeric comparisons;
#      %N                   keeps every N-th of the rows left (the first, the 1+N-th, ...), so
#                           that markers of a long history stay apart;
#      +NAME=NUMBER         adds a constant column NAME (e.g. an applied load used as reference);
#      +NAME=slope(K,X,Y)   adds the guide Y_a (X / X_a)^K, anchored at the row with the smallest
#                           X (the finest mesh of a convergence table): slope K on log-log axes.
#    The source must not contain quoted fields; VALUE must not contain '@', '+', '%' or '/'.
#  - A spec whose CSV does not exist (yet) is skipped with a message; a plot that fails (bad
#    column, bad spec, pfem error) makes the script exit with status 1 and the spec's name,
#    after the report has been written.
set -euo pipefail
cd "$(dirname "$0")/.."
if [ "${1:-}" != "--no-run" ]; then
  bash scripts/build.sh
  (cd build && ctest -L validation -j "$(nproc)" --output-on-failure) || true
fi

root=$(pwd)
pfem=build/app/pfem
plots=docs/validation/plots
img=docs/validation/img
out=docs/validation.md

# --- JSON access (jq, else python3) -------------------------------------------------------------
json_files() {  # the distinct "file" entries of a spec (top-level default and per curve)
  if command -v jq >/dev/null; then
    jq -r '([.file] + [(.curves // [])[] | .file?]) | map(select(type == "string")) | unique | .[]' "$1"
  else
    python3 -c 'import json,sys
s=json.load(open(sys.argv[1])); fs={c.get("file") for c in s.get("curves",[])}|{s.get("file")}
print("\n".join(sorted(f for f in fs if isinstance(f,str))))' "$1"
  fi
}
json_title() {
  if command -v jq >/dev/null; then jq -r '.title // ""' "$1"
  else python3 -c 'import json,sys; print(json.load(open(sys.argv[1])).get("title",""))' "$1"; fi
}

# Title as plain text for the alt text of an image: PLplot's Greek escapes (#ga ... #gw) become
# the letters, a #d/#u (#u/#d) excursion from the base line becomes _ (^), other escapes are
# dropped, ## is a literal #.
plain_text() {
  awk '
    BEGIN {
      n = split("a α b β g γ d δ e ε z ζ y η h θ i ι k κ l λ m μ n ν c ξ o ο p π r ρ s σ t τ " \
                "u υ f φ x χ q ψ w ω G Γ D Δ H Θ L Λ P Π S Σ F Φ Q Ψ W Ω", g, " ")
      for (k = 1; k < n; k += 2) greek[g[k]] = g[k + 1]
    }
    {
      out = ""; level = 0; s = $0
      while ((i = index(s, "#")) > 0) {
        out = out substr(s, 1, i - 1); c = substr(s, i + 1, 1); s = substr(s, i + 2)
        if (c == "#") out = out "#"
        else if (c == "g") { l = substr(s, 1, 1); s = substr(s, 2); if (l in greek) out = out greek[l] }
        else if (c == "u") { if (level == 0) out = out "^"; ++level }
        else if (c == "d") { if (level == 0) out = out "_"; --level }
      }
      print out s
    }'
}

# --- Which case a spec belongs to ---------------------------------------------------------------
known_cases() {
  {
    for f in tests/validation/*.cpp tests/validation/pending/*.cpp; do
      if [ -f "$f" ]; then basename "$f" .cpp; fi
    done
    for d in build/validation/*/; do
      if [ -d "$d" ]; then basename "$d"; fi
    done
  } | sort -u
}
case_of_spec() {  # longest case name c with spec name == c or c_<suffix>
  local name=$1 best="" c
  while read -r c; do
    [ -n "$c" ] || continue
    if [ "$name" = "$c" ] || [ "${name#"${c}"_}" != "$name" ]; then
      [ ${#c} -gt ${#best} ] && best=$c
    fi
  done < <(known_cases)
  echo "$best"
}

# --- Derived tables ----------------------------------------------------------------------------
# derive SRC DST OPS: OPS holds one operation a line ("@COL=VALUE", "%N" or "+NAME=EXPR").
derive() {
  OPS=$3 awk -F, -v src="$1" '
    function trim(s) { gsub(/^[ \t\r]+|[ \t\r]+$/, "", s); return s }
    function isnum(s) { return s ~ /^[-+]?([0-9]+\.?[0-9]*|\.[0-9]+)([eE][-+]?[0-9]+)?$/ }
    function fail(msg) { print src ": " msg > "/dev/stderr"; bad = 1; exit 1 }
    function keep(v, o, w) {  # v (field) o w (operand)
      if (o == "=") return v == w || (isnum(v) && isnum(w) && v + 0 == w + 0)
      if (!isnum(v)) return 0
      if (o == "<") return v + 0 < w + 0
      if (o == ">") return v + 0 > w + 0
      if (o == "<=") return v + 0 <= w + 0
      return v + 0 >= w + 0
    }
    BEGIN {
      n = split(ENVIRON["OPS"], op, "\n"); every = 1
      for (k = 1; k <= n; ++k) {
        kind[k] = substr(op[k], 1, 1); body = substr(op[k], 2)
        if (kind[k] == "%") {
          if (body !~ /^[1-9][0-9]*$/) fail("bad thinning \"" op[k] "\" (expected %N, N >= 1)")
          every = body + 0; continue
        }
        if (kind[k] != "@" && kind[k] != "+") fail("bad operation \"" op[k] "\"")
        if (match(body, /(<=|>=|<|>|=)/) < 2) fail("bad operation \"" op[k] "\"")
        key[k] = trim(substr(body, 1, RSTART - 1)); cmp[k] = substr(body, RSTART, RLENGTH)
        val[k] = trim(substr(body, RSTART + RLENGTH))
        if (kind[k] == "@" && cmp[k] != "=" && !isnum(val[k]))
          fail("\"" op[k] "\": a comparison needs a number")
        if (kind[k] == "+" && cmp[k] != "=") fail("bad operation \"" op[k] "\" (expected +NAME=...)")
        if (kind[k] == "+" && val[k] ~ /^slope\(/) {
          if (val[k] !~ /^slope\([^,()]+,[^,()]+,[^,()]+\)$/)
            fail("bad guide \"" val[k] "\" (expected slope(K,X,Y))")
          split(substr(val[k], 7, length(val[k]) - 7), arg, ",")
          sk[k] = trim(arg[1]); sx[k] = trim(arg[2]); sy[k] = trim(arg[3])
          if (!isnum(sk[k])) fail("slope order \"" sk[k] "\" is not a number")
        } else if (kind[k] == "+" && !isnum(val[k])) {
          fail("constant column " key[k] ": \"" val[k] "\" is not a number")
        }
      }
    }
    /^[ \t\r]*$/ || /^[ \t]*#/ { next }
    !header {
      header = trim($0); nc = NF
      for (i = 1; i <= NF; ++i) col[trim($i)] = i
      for (k = 1; k <= n; ++k) {
        if (kind[k] == "@" && !(key[k] in col)) fail("no column \"" key[k] "\"")
        if (kind[k] == "+" && (key[k] in col)) fail("column \"" key[k] "\" exists already")
        if (sx[k] != "" && !(sx[k] in col)) fail("no column \"" sx[k] "\"")
        if (sy[k] != "" && !(sy[k] in col)) fail("no column \"" sy[k] "\"")
      }
      next
    }
    {
      if (NF != nc) fail("line " FNR ": " NF " fields, header has " nc)
      for (k = 1; k <= n; ++k)
        if (kind[k] == "@" && !keep(trim($(col[key[k]])), cmp[k], val[k])) next
      if ((matched++) % every != 0) next
      row[++nr] = trim($0)
      for (k = 1; k <= n; ++k) {
        if (sx[k] == "") continue
        x = trim($(col[sx[k]])); y = trim($(col[sy[k]]))
        if (isnum(x) && isnum(y) && x + 0 > 0 && (!(k in ax) || x + 0 < ax[k])) { ax[k] = x + 0; ay[k] = y + 0 }
      }
    }
    END {
      if (bad) exit 1
      if (!header) fail("no header row")
      if (nr == 0) fail("no row matches the filter")
      line = header
      for (k = 1; k <= n; ++k) if (kind[k] == "+") line = line "," key[k]
      print line
      for (r = 1; r <= nr; ++r) {
        line = row[r]; split(row[r], f, ",")
        for (k = 1; k <= n; ++k) {
          if (kind[k] != "+") continue
          if (sx[k] == "") { line = line "," val[k]; continue }
          x = trim(f[col[sx[k]]])
          g = (k in ax) && isnum(x) && x + 0 > 0 ? sprintf("%.10g", ay[k] * (x / ax[k]) ^ sk[k]) : ""
          line = line "," g
        }
        print line
      }
    }' "$1" > "$2"
}

# stage_file CASEDIR STAGEDIR FILE: makes STAGEDIR/FILE from the case folder (a link, or a derived
# table). Returns 1 if the CSV does not exist (skip), 2 on an error (fail).
stage_file() {
  local dir=$1 stage=$2 file=$3
  case "$file" in
    /* | *..*) echo "  \"$file\": only file names inside build/validation/<case>/ are supported" >&2
               return 2 ;;
  esac
  mkdir -p "$stage/$(dirname "$file")"
  if [ -f "$dir/$file" ]; then
    ln -s "$root/$dir/$file" "$stage/$file"
    return 0
  fi
  local name=${file%.csv} stem ops="" rest tok
  stem=${name%%[@+%]*}
  rest=${name#"$stem"}
  if [ -z "$rest" ] || [ "$name" = "$file" ]; then return 1; fi
  [ -f "$dir/$stem.csv" ] || return 1
  while [ -n "$rest" ]; do  # split "@a=1%4+b=2" into "@a=1", "%4" and "+b=2"
    tok=${rest:0:1}
    rest=${rest:1}
    tok=$tok${rest%%[@+%]*}
    rest=${rest#"${rest%%[@+%]*}"}
    ops=${ops:+$ops$'\n'}$tok
  done
  derive "$dir/$stem.csv" "$stage/$file" "$ops" || return 2
}

# --- Figures -------------------------------------------------------------------------------------
mkdir -p "$img"
rm -f "$img"/*.png
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
failed=()
declare -A fig_notes  # case -> markdown lines for the report
if [ ! -x "$pfem" ]; then
  echo "error: $pfem not found: build pfem (scripts/build.sh) to draw the report figures" >&2
  failed+=("all specs (no $pfem)")
else
  # Version order, so that <case>_10 comes after <case>_9.
  while read -r spec; do
    [ -f "$spec" ] || continue
    name=$(basename "$spec" .json)
    case=$(case_of_spec "$name")
    if [ -z "$case" ]; then
      echo "plot $name: FAILED: no validation case matches the name (expected <case>[_<n>].json)" >&2
      failed+=("$name")
      continue
    fi
    dir=build/validation/$case
    if [ ! -d "$dir" ]; then
      echo "plot $name: skipped: $dir/ does not exist (validation.$case has not run)"
      continue
    fi
    stage=$tmp/$name
    mkdir -p "$stage"
    cp "$spec" "$stage/$name.json"
    fail_note="*Figure \`$name\` FAILED (see the output of scripts/validation_report.sh).*"$'\n\n'
    if ! files=$(json_files "$spec"); then
      echo "plot $name: FAILED: $spec is not valid JSON" >&2
      failed+=("$name")
      fig_notes[$case]+=$fail_note
      continue
    fi
    status=0
    missing=()
    while read -r f; do
      [ -n "$f" ] || continue
      rc=0
      stage_file "$dir" "$stage" "$f" || rc=$?
      if [ $rc -eq 1 ]; then missing+=("$f"); elif [ $rc -ne 0 ]; then status=2; fi
    done <<< "$files"
    if [ $status -ne 0 ]; then
      echo "plot $name: FAILED: could not make a derived table (see above)" >&2
      failed+=("$name")
      fig_notes[$case]+=$fail_note
      continue
    fi
    if [ ${#missing[@]} -gt 0 ]; then
      echo "plot $name: skipped: missing $(printf '%s ' "${missing[@]/#/$dir/}")"
      fig_notes[$case]+="*Figure \`$name\` not drawn: \`${missing[*]}\` missing in \`$dir/\`.*"$'\n\n'
      continue
    fi
    # pfem names the staged copies; map them back to the spec and the case folder in messages.
    if ! "$pfem" plot --spec "$stage/$name.json" --out "$img/$name.png" > /dev/null 2> "$tmp/stderr"; then
      sed -e "s|$stage/$name.json|$spec|g" -e "s|$stage/|$dir/|g" "$tmp/stderr" >&2
      echo "plot $name: FAILED ($spec)" >&2
      failed+=("$name")
      fig_notes[$case]+=$fail_note
      continue
    fi
    echo "plot $name: $img/$name.png"
    alt=$(json_title "$spec" | plain_text)
    fig_notes[$case]+="![${alt:-$name}](validation/img/$name.png)"$'\n\n'
    fig_notes[$case]+="*\`$name\`: drawn by \`pfem plot --spec docs/validation/plots/$name.json\`.*"$'\n\n'
  done < <(printf '%s\n' "$plots"/*.json | sort -V)
fi

# --- Report ------------------------------------------------------------------------------------
{
  echo "# Validation report"
  echo
  echo "Generated by \`scripts/validation_report.sh\` on $(date -u +%Y-%m-%d) from the figures the"
  echo "validation tests measured (\`ctest -L validation\`; each test asserts its tolerances and"
  echo "the comments in \`tests/validation/<case>.cpp\` say why each tolerance is right)."
  echo "Curves are in \`build/validation/<case>/*.csv\`; the figures are drawn from them by"
  echo "\`pfem plot\` with the specs in \`docs/validation/plots/\` (see docs/plotting.md)."
  echo
  for dir in build/validation/*/; do
    [ -d "$dir" ] || continue
    case=$(basename "$dir")
    echo "## validation.$case"
    echo
    if [ -f "docs/validation/$case.md" ]; then cat "docs/validation/$case.md"; echo; fi
    if [ -n "${fig_notes[$case]:-}" ]; then printf '%s' "${fig_notes[$case]}"; fi
    for md in "$dir"*.md; do
      [ -f "$md" ] || continue
      name=$(basename "$md" .md)
      [ "$name" = results ] || { echo "### $name"; echo; }
      cat "$md"
      echo
    done
    for png in "$dir"*.png; do
      [ -f "$png" ] || continue
      cp "$png" "$img/${case}_$(basename "$png")"
      echo "![${case}](validation/img/${case}_$(basename "$png"))"
      echo
    done
  done
} > "$out"
echo "wrote $out"
if [ ${#failed[@]} -gt 0 ]; then
  echo "error: plot failed for: ${failed[*]}" >&2
  exit 1
fi
