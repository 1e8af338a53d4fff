#!/usr/bin/env bash
# cmake --install BUILD_DIR --prefix P into a temporary P, then what a user
# of the installed tree does: P/bin/granheat checks the installed default
# config, /usr/bin/python3 imports the installed Python package from P, and
# the configs and docs are where the README says.
#
#   tests/check_install.sh BUILD_DIR PYTHON_INSTALL_DIR   (ctest Install.*)
#
# Exit 0 pass, 1 fail, 77 skip (no /usr/bin/python3).
set -uo pipefail
build="${1:?usage: check_install.sh BUILD_DIR PYTHON_INSTALL_DIR}"
python_dir="${2:?usage: check_install.sh BUILD_DIR PYTHON_INSTALL_DIR}"
fail() {
  echo "check_install: FAIL: $*" >&2
  exit 1
}
[[ -x /usr/bin/python3 ]] || { echo "check_install: skipped: no /usr/bin/python3"; exit 77; }
prefix="$(mktemp -d "${TMPDIR:-/tmp}/granheat_install.XXXXXX")"
trap 'rm -rf "$prefix"' EXIT

cmake --install "$build" --prefix "$prefix" >"$prefix.log" 2>&1 || { cat "$prefix.log"; rm -f "$prefix.log"; fail "cmake --install failed"; }
rm -f "$prefix.log"

[[ -x "$prefix/bin/granheat" ]] || fail "no $prefix/bin/granheat"
for f in share/granheat/configs/default.toml share/granheat/configs/scenarios/shear_heating.toml \
  share/doc/granheat/README.md share/doc/granheat/python_README.md share/doc/granheat/architecture.md; do
  [[ -f "$prefix/$f" ]] || fail "no $f under the prefix"
done

# Run from elsewhere, so that nothing of the source tree is picked up.
cd "$prefix" || fail "cannot enter $prefix"
out="$("$prefix/bin/granheat" check "$prefix/share/granheat/configs/default.toml" 2>&1)" ||
  fail "installed granheat check of the installed default.toml failed: $out"
scenario="$("$prefix/bin/granheat" check "$prefix/share/granheat/configs/scenarios/shear_heating.toml" 2>&1)" ||
  fail "installed granheat check of an installed scenario failed: $scenario"

where="$(PYTHONPATH="$prefix/$python_dir" /usr/bin/python3 -c 'import granheat, granheat.output; print(granheat.__file__)' 2>&1)" ||
  fail "/usr/bin/python3 cannot import the installed package: $where"
[[ "$where" == "$prefix/$python_dir/granheat/"* ]] || fail "imported granheat from $where, not from the prefix"
echo "check_install: installed into a temporary prefix; granheat check and 'import granheat' work from it"
