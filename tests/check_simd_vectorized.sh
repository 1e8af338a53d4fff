#!/bin/sh
# SimdKernels.LawsAreVectorized: in the object file of each instruction set,
# every instantiation of the contact laws (contact_laws_body.hpp) computes
# its square roots on packed vectors (sqrtpd on xmm for the generic SSE2
# kernel, vsqrtpd on ymm / zmm for AVX2 / AVX-512), i.e. the compiler
# vectorized the `omp simd` loop. A loop left scalar gives the same bits and
# passes every other test; on an AVX2-only CPU it made the laws half of the
# step (GCC's default -ftrapping-math kept them scalar, CMakeLists.txt).
# Likewise every instantiation of the conduction kernel (stage 3b) has a
# packed multiply (mulpd / vmulpd on vectors of the same widths).
# usage: check_simd_vectorized.sh OBJECT...
status=0
checked=0
# kernel_report DISASSEMBLY PATTERN FUNCTION: per instantiation of FUNCTION,
# 1 when PATTERN is in it (else 0), then its name.
kernel_report() {
  printf '%s\n' "$1" | awk -v packed="$2" '
    /^[0-9a-f]+ <.*>:$/ { if (name != "") print found, name; name = $0; found = 0; next }
    $0 ~ packed { found = 1 }
    END { if (name != "") print found, name }' | grep "$3<"
}
# expect_vectorized DISASSEMBLY PATTERN FUNCTION COUNT WHAT (of object $obj)
expect_vectorized() {
  report=$(kernel_report "$1" "$2" "$3")
  functions=$(printf '%s\n' "$report" | grep -c "$3<")
  scalar=$(printf '%s\n' "$report" | grep '^0 ')
  if [ "$functions" -ne "$4" ]; then
    echo "$obj: $functions $3 instantiations, expected $4" >&2
    status=1
  fi
  if [ -n "$scalar" ]; then
    echo "$obj: $3 without a packed $5 (not vectorized):" >&2
    printf '%s\n' "$scalar" >&2
    status=1
  fi
}
for obj in "$@"; do
  case $obj in
    *contact_laws_generic*) packed='sqrtpd[[:space:]].*%xmm' multiply='mulpd[[:space:]].*%xmm' ;;
    *contact_laws_avx2*) packed='vsqrtpd[[:space:]].*%ymm' multiply='vmulpd[[:space:]].*%ymm' ;;
    *contact_laws_avx512*) packed='vsqrtpd[[:space:]].*%[yz]mm' multiply='vmulpd[[:space:]].*%[yz]mm' ;;
    *) continue ;;
  esac
  checked=$((checked + 1))
  disassembly=$(objdump -d -C --no-show-raw-insn "$obj")
  expect_vectorized "$disassembly" "$packed" contact_laws 8 'square root'
  expect_vectorized "$disassembly" "$multiply" conduction 8 multiply
done
if [ "$checked" -eq 0 ]; then
  echo "no contact_laws_* kernel object among the arguments" >&2
  exit 1
fi
echo "checked $checked kernel objects"
exit $status
