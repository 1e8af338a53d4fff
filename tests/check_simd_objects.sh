#!/bin/sh
# SimdKernels.ShareNoInlineCode: the object files of the AVX2 / AVX-512
# contact-law kernels must define nothing but their own kernel table, their
# pair-geometry and conduction kernels and local (internal) symbols. A weak definition there (an inline function of a
# header, not inlined) could be the copy the linker keeps for the whole
# program, and the generic code would then run AVX instructions on a CPU
# without them.
# usage: check_simd_objects.sh OBJECT...
status=0
checked=0
for obj in "$@"; do
  case $obj in
    *contact_laws_avx*) ;;
    *) continue ;;
  esac
  checked=$((checked + 1))
  # (typeinfo objects, which UBSan's function check emits, are data: the same
  # bytes whatever the instruction set.)
  bad=$(nm -C --defined-only "$obj" | awk '$2 !~ /^[trdbn]$/' | grep -v 'granheat::detail::simd_avx[0-9]*::\(kernel_table()\|pair_geometry_kernel()\|conduction_kernel(unsigned long, bool)\)$' |
    grep -v ' typeinfo \(name \)\{0,1\}for ')
  if [ -n "$bad" ]; then
    echo "$obj defines shared symbols:" >&2
    echo "$bad" >&2
    status=1
  fi
done
if [ "$checked" -eq 0 ]; then
  echo "no contact_laws_avx* object among the arguments" >&2
  exit 1
fi
echo "checked $checked kernel objects"
exit $status
