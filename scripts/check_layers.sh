#!/bin/sh
# Layers.DependencyDirection: every module (a folder of include/granheat/
# and src/) includes only the modules below it, in the order of
# GRANHEAT_LAYERS in CMakeLists.txt (lowest first). With a links file (one
# line per module: the module, then every module its CMake target links,
# directly or not; CMakeLists.txt writes it), an included module must also
# be one the target links.
# Prints file:line, the module and the one it must not include; exit 1 if any.
# usage: check_layers.sh [ROOT [LINKS_FILE]]
root=${1:-$(cd "$(dirname "$0")/.." && pwd)}
links=${2:-}
layers=$(sed -n 's/^set(GRANHEAT_LAYERS \([a-z_ ]*\))$/\1/p' "$root/CMakeLists.txt")
if [ -z "$layers" ]; then
  echo "no set(GRANHEAT_LAYERS ...) line in $root/CMakeLists.txt" >&2
  exit 2
fi
if [ -n "$links" ] && [ ! -r "$links" ]; then
  echo "cannot read the links file $links" >&2
  exit 2
fi
cd "$root" || exit 2
# Every file of a module folder (src/main.cpp, the executable, is above all
# of them), then each of its #include "granheat/<module>/...".
{
  find include/granheat src -mindepth 2 -type f \( -name '*.hpp' -o -name '*.cpp' -o -name '*.h' \) |
    sed 's/^/FILE /'
  find include/granheat src -mindepth 2 -type f \( -name '*.hpp' -o -name '*.cpp' -o -name '*.h' \) -print0 |
    xargs -0 grep -nE '^[[:space:]]*#[[:space:]]*include[[:space:]]*["<]granheat/' /dev/null
} | LC_ALL=C sort | awk -v layers="$layers" -v links="$links" '
  BEGIN {
    n = split(layers, order, " ")
    for (k = 1; k <= n; ++k) rank[order[k]] = k
    chain = order[1]
    for (k = 2; k <= n; ++k) chain = chain " < " order[k]
    if (links != "")
      while ((getline line < links) > 0) {
        m = split(line, w, " ")
        for (k = 2; k <= m; ++k) linked[w[1], w[k]] = 1
        has_links[w[1]] = 1
      }
    bad = 0
  }
  function module_of(path, parts) {
    split(path, parts, "/")
    return parts[1] == "include" ? parts[3] : parts[2]
  }
  $1 == "FILE" {
    m = module_of($2)
    if (!(m in rank) && !(m in unknown)) {
      unknown[m] = 1
      print $2 ": folder " m " is no module of GRANHEAT_LAYERS (CMakeLists.txt): add it to the order"
      bad = 1
    }
    if (links != "" && (m in rank) && !(m in has_links) && !(m in unlinked)) {
      unlinked[m] = 1
      print $2 ": module " m " has no CMake target in the links file " links
      bad = 1
    }
    next
  }
  {
    file = $0; sub(/:.*/, "", file)
    rest = substr($0, length(file) + 2)
    line = rest; sub(/:.*/, "", line)
    text = substr(rest, length(line) + 2)
    inc = text; sub(/^[^"<]*["<]/, "", inc); sub(/[">].*$/, "", inc)
    split(inc, p, "/")
    m = module_of(file); t = p[2]
    if (!(m in rank)) next  # reported above
    if (!(t in rank)) {
      print file ":" line ": module " m " includes " inc ": " t " is no module (" chain ")"
      bad = 1
    } else if (rank[t] > rank[m]) {
      print file ":" line ": module " m " includes " inc ": " t " is above " m " (" chain ")"
      bad = 1
    } else if (links != "" && t != m && !((m, t) in linked)) {
      print file ":" line ": module " m " includes " inc " but its CMake target does not link " t
      bad = 1
    }
  }
  END {
    if (bad) exit 1
    print "layers ok: " chain
  }'
