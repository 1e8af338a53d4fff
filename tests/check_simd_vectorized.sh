#!/bin/sh
# SimdKernels.LawsAreVectorized: in the object file of each instruction set,
# every instantiation of the contact laws (contact_laws_body.hpp) computes
# its square roots on packed vectors (sqrtpd on xmm for the generic SSE2
# kernel, vsqrtpd on ymm / zmm for AVX2 / AVX-512), i.e. the compiler
# vectorized the `omp simd` loop. A loop left scalar gives the same bits and
# passes every other test; on an AVX2-only CPU it made the laws half of the
# step (GCC's default -ftrapping-math kept them scalar, CMakeLists.txt).
# usage: check_simd_vectorized.sh OBJECT...
status=0
checked=0
for obj in "$@"; do
  case $obj in
    *contact_laws_generic*) packed='sqrtpd[[:space:]].*%xmm' ;;
    *contact_laws_avx2*) packed='vsqrtpd[[:space:]].*%ymm' ;;
    *contact_laws_avx512*) packed='vsqrtpd[[:space:]].*%[yz]mm' ;;
    *) continue ;;
  esac
  checked=$((checked + 1))
  # Per function of the object: its name, then 1 when a packed square root is in it.
  report=$(objdump -d -C --no-show-raw-insn "$obj" | awk -v packed="$packed" '
    /^[0-9a-f]+ <.*>:$/ { if (name != "") print found, name; name = $0; found = 0; next }
    $0 ~ packed { found = 1 }
    END { if (name != "") print found, name }' | grep 'contact_laws<')
  functions=$(printf '%s\n' "$report" | grep -c 'contact_laws<')
  scalar=$(printf '%s\n' "$report" | grep '^0 ')
  if [ "$functions" -ne 16 ]; then
    echo "$obj: $functions contact_laws instantiations, expected 16" >&2
    status=1
  fi
  if [ -n "$scalar" ]; then
    echo "$obj: contact laws without a packed square root (not vectorized):" >&2
    printf '%s\n' "$scalar" >&2
    status=1
  fi
done
if [ "$checked" -eq 0 ]; then
  echo "no contact_laws_* kernel object among the arguments" >&2
  exit 1
fi
echo "checked $checked kernel objects"
exit $status
