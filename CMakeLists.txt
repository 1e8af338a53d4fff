cmake_minimum_required(VERSION 3.20)
project(granheat VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
# Release at -O3, portable unless the user opts in to the host ISA.
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")
option(GRANHEAT_NATIVE "Compile for the host CPU (-march=native)" OFF)
option(GRANHEAT_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(GRANHEAT_WERROR "Treat warnings in the project's own code as errors" OFF)
option(GRANHEAT_TESTS "Build the unit tests" ON)
# MPI batch mode (mpirun -np R granheat batch): AUTO builds it when an MPI
# (Debian: libopenmpi-dev) is found, except with GRANHEAT_SANITIZE or
# GRANHEAT_FUZZ; ON requires it; OFF leaves it out.
set(GRANHEAT_MPI AUTO CACHE STRING "MPI batch mode: AUTO (if MPI is found), ON, OFF")
set_property(CACHE GRANHEAT_MPI PROPERTY STRINGS AUTO ON OFF)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(SUNDIALS 6.4 REQUIRED COMPONENTS cvode sunlinsolklu sunlinsolspgmr sunmatrixsparse nvecserial)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
find_package(OpenMP REQUIRED COMPONENTS CXX)

set(GRANHEAT_WARNINGS -Wall -Wextra -Wpedantic)
if(GRANHEAT_WERROR)
  list(APPEND GRANHEAT_WARNINGS -Werror)
endif()

# Sources of module folders built outside their module's library: the MPI
# batch (granheat_mpi), and the x86 kernels on other processors.
set(GRANHEAT_OUTSIDE_MODULES ${PROJECT_SOURCE_DIR}/src/app/batch_mpi.cpp)

# The contact-law kernels (include/granheat/forces/contact_laws.hpp) are
# compiled once per x86-64 instruction set and picked at run time; on other
# processors only the generic one is built. No FMA contraction in them, so
# that every kernel gives the same bits as the generic one.
set(GRANHEAT_SIMD_X86 OFF)
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64|amd64" AND CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  set(GRANHEAT_SIMD_X86 ON)
endif()
if(GRANHEAT_SIMD_X86)
  # Hardware gathers for the pair geometry's AVX-512 gathers, which GCC's
  # generic tuning emulates with scalar loads (docs/bench.md, "Build choices").
  set(GRANHEAT_AVX512_FLAGS -mavx2 -mfma -mavx512f -mavx512dq -mavx512vl -mavx512bw -mprefer-vector-width=512
    -ffp-contract=off)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    list(APPEND GRANHEAT_AVX512_FLAGS -mtune-ctrl=use_gather_2parts,use_gather_4parts,use_gather)
  endif()
  set_source_files_properties(${PROJECT_SOURCE_DIR}/src/forces/contact_laws_avx2.cpp
    PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma;-ffp-contract=off")
  set_source_files_properties(${PROJECT_SOURCE_DIR}/src/forces/contact_laws_avx512.cpp
    PROPERTIES COMPILE_OPTIONS "${GRANHEAT_AVX512_FLAGS}")
else()
  list(APPEND GRANHEAT_OUTSIDE_MODULES ${PROJECT_SOURCE_DIR}/src/forces/contact_laws_avx2.cpp
    ${PROJECT_SOURCE_DIR}/src/forces/contact_laws_avx512.cpp)
endif()
# Every kernel, the generic one too, with -fno-trapping-math: under GCC's
# default -ftrapping-math a floating-point operation may raise a flag, so it
# is not executed on lanes whose branch is not taken, and the laws' loop
# (clamps, Coulomb sliding) stays scalar with branches unless the target
# has AVX-512 masking; so does the fused thermal step's update loop
# (thermal/explicit_integrator). Nothing in granheat reads the flags, and the
# results are the same bits (SimdKernels tests; docs/bench.md, "Build choices").
set_property(SOURCE
  ${PROJECT_SOURCE_DIR}/src/forces/contact_laws_generic.cpp
  ${PROJECT_SOURCE_DIR}/src/forces/contact_laws_avx2.cpp
  ${PROJECT_SOURCE_DIR}/src/forces/contact_laws_avx512.cpp
  ${PROJECT_SOURCE_DIR}/src/thermal/explicit_integrator.cpp
  APPEND PROPERTY COMPILE_OPTIONS -fno-trapping-math)
# The fused thermal step has an AVX2 clone (target_clones): no contraction
# into FMA there either, so that it gives the default clone's bits.
set_property(SOURCE ${PROJECT_SOURCE_DIR}/src/thermal/explicit_integrator.cpp
  APPEND PROPERTY COMPILE_OPTIONS -ffp-contract=off)
# clang reports an `omp simd` loop it did not vectorize as a warning (an
# error with GRANHEAT_WERROR); at -O1 with the sanitizers it never does
# (the contact laws, the fused thermal step, the list's displacement check).
if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  foreach(kernel forces/contact_laws_generic forces/contact_laws_avx2 forces/contact_laws_avx512 thermal/explicit_integrator
          neighbor/neighbor_list)
    set_property(SOURCE ${PROJECT_SOURCE_DIR}/src/${kernel}.cpp APPEND PROPERTY COMPILE_OPTIONS -Wno-pass-failed)
  endforeach()
endif()
# ---------------------------------------------------------------------------
# The library: one target per module, granheat_module_<name>, from the
# module's folder src/<name>/*.cpp (INTERFACE when it has none). The order
# is the layering, lowest first: a module includes and links only modules
# before it. granheat_module() checks the links, scripts/check_layers.sh
# (test Layers.DependencyDirection) the includes. Third-party libraries are
# private to the module that uses them.
# ---------------------------------------------------------------------------
set(GRANHEAT_LAYERS core state cell integrate contact forces neighbor thermal measure io scenario app)

# What every library of granheat's sources compiles with besides the
# settings it gets from granheat_module_core (the fuzz subject too).
function(granheat_library_settings name)
  target_compile_definitions(${name} PRIVATE GRANHEAT_SIMD_X86=$<BOOL:${GRANHEAT_SIMD_X86}>)
  target_compile_options(${name} PRIVATE ${GRANHEAT_WARNINGS})
endfunction()

# granheat_module(NAME [PUBLIC item...] [PRIVATE item...]): an item is a
# module of GRANHEAT_LAYERS (below NAME) or a third-party target / library.
# Records the modules NAME links, directly or not, for check_layers.sh.
function(granheat_module name)
  cmake_parse_arguments(PARSE_ARGV 1 arg "" "" "PUBLIC;PRIVATE")
  list(FIND GRANHEAT_LAYERS ${name} rank)
  if(rank LESS 0)
    message(FATAL_ERROR "granheat_module(${name}): not a module of GRANHEAT_LAYERS")
  endif()
  set(target granheat_module_${name})
  set(closure "")
  foreach(scope PUBLIC PRIVATE)
    set(items_${scope} "")
    foreach(item IN LISTS arg_${scope})
      list(FIND GRANHEAT_LAYERS ${item} item_rank)
      if(item_rank LESS 0)
        list(APPEND items_${scope} ${item})
      elseif(NOT item_rank LESS rank)
        message(FATAL_ERROR "granheat_module(${name}) links module ${item}, which is not below it "
                            "(GRANHEAT_LAYERS: ${GRANHEAT_LAYERS})")
      else()
        list(APPEND items_${scope} granheat_module_${item})
        list(APPEND closure ${item} ${GRANHEAT_LINKS_${item}})
      endif()
    endforeach()
  endforeach()
  list(REMOVE_DUPLICATES closure)
  set(GRANHEAT_LINKS_${name} ${closure} PARENT_SCOPE)
  file(GLOB sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/${name}/*.cpp)
  if(sources)
    list(REMOVE_ITEM sources ${GRANHEAT_OUTSIDE_MODULES})
  endif()
  if(sources)
    add_library(${target} STATIC ${sources})
    granheat_library_settings(${target})
    target_link_libraries(${target} PUBLIC ${items_PUBLIC} PRIVATE ${items_PRIVATE})
  else()
    add_library(${target} INTERFACE)
    target_link_libraries(${target} INTERFACE ${items_PUBLIC} ${items_PRIVATE})
  endif()
endfunction()

# core (header-only) carries what every module compiles and links with.
granheat_module(core PUBLIC Eigen3::Eigen OpenMP::OpenMP_CXX)
target_include_directories(granheat_module_core INTERFACE ${PROJECT_SOURCE_DIR}/include)
target_compile_definitions(granheat_module_core INTERFACE GRANHEAT_VERSION="${PROJECT_VERSION}")
# No FMA contraction with the host ISA either: every kernel and code path
# keeps the portable build's bits (tests compare them bitwise); the host
# ISA is for its wider vectors, not the fused roundings.
if(GRANHEAT_NATIVE)
  target_compile_options(granheat_module_core INTERFACE -march=native -ffp-contract=off)
endif()
# sqrt and friends without errno: the compiler then emits the bare sqrtsd and
# may drop unused results (no finite-input behaviour changes).
target_compile_options(granheat_module_core INTERFACE -fno-math-errno)
# ASan + UBSan for everything that links the library; every UBSan report is
# fatal (-fno-sanitize-recover=all), so a test with undefined behaviour fails.
# _GLIBCXX_ASSERTIONS adds libstdc++'s cheap bounds and precondition checks
# (operator[], front(), ...), which ASan misses inside a vector's capacity.
if(GRANHEAT_SANITIZE)
  target_compile_options(granheat_module_core INTERFACE -fsanitize=address,undefined -fno-sanitize-recover=all
    -fno-omit-frame-pointer)
  target_compile_definitions(granheat_module_core INTERFACE _GLIBCXX_ASSERTIONS)
  target_link_options(granheat_module_core INTERFACE -fsanitize=address,undefined)
endif()
granheat_module(state PUBLIC core)
granheat_module(cell PUBLIC core)
granheat_module(integrate PUBLIC core state cell)
granheat_module(contact PUBLIC core)
granheat_module(forces PUBLIC core state cell contact)
granheat_module(neighbor PUBLIC core state cell)
granheat_module(thermal PUBLIC core state cell contact forces
  PRIVATE SUNDIALS::cvode SUNDIALS::sunlinsolklu SUNDIALS::sunlinsolspgmr SUNDIALS::sunmatrixsparse
          SUNDIALS::nvecserial)
granheat_module(measure PUBLIC core state cell forces thermal)
granheat_module(io PUBLIC core state cell thermal measure PRIVATE ${HDF5_C_LIBRARIES})
target_include_directories(granheat_module_io SYSTEM PRIVATE ${HDF5_C_INCLUDE_DIRS})
granheat_module(scenario PUBLIC core state cell contact forces thermal io PRIVATE tomlplusplus::tomlplusplus)
granheat_module(app PUBLIC core state cell integrate contact forces neighbor thermal measure io scenario)

# Every module not yet in the order fails here (and in check_layers.sh).
file(GLOB module_dirs LIST_DIRECTORIES true ${PROJECT_SOURCE_DIR}/src/* ${PROJECT_SOURCE_DIR}/include/granheat/*)
foreach(dir IN LISTS module_dirs)
  get_filename_component(module ${dir} NAME)
  if(IS_DIRECTORY ${dir} AND NOT TARGET granheat_module_${module})
    message(FATAL_ERROR "${dir}: module ${module} is not in GRANHEAT_LAYERS (no granheat_module(${module}))")
  endif()
endforeach()

# The modules each module links, directly or not (check_layers.sh).
set(GRANHEAT_LINKS_TEXT "")
foreach(module IN LISTS GRANHEAT_LAYERS)
  string(JOIN " " line ${module} ${GRANHEAT_LINKS_${module}})
  string(APPEND GRANHEAT_LINKS_TEXT "${line}\n")
endforeach()
file(WRITE ${PROJECT_BINARY_DIR}/granheat_layers.txt "${GRANHEAT_LINKS_TEXT}")

# granheat_core: the whole library, for the executables, tests and bench.
add_library(granheat_core INTERFACE)
foreach(module IN LISTS GRANHEAT_LAYERS)
  target_link_libraries(granheat_core INTERFACE granheat_module_${module})
endforeach()

add_executable(granheat src/main.cpp)
target_link_libraries(granheat PRIVATE granheat_core CLI11::CLI11)
target_compile_options(granheat PRIVATE ${GRANHEAT_WARNINGS})

# cmake --install: the binary, and beside it the Python package (python/granheat,
# pure Python) in the interpreter's site directory under the same prefix
# (/usr/local/lib/python3.N/dist-packages, on Debian's sys.path).
include(GNUInstallDirs)
install(TARGETS granheat RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
set(GRANHEAT_PYTHON_SITE "lib/python3/dist-packages")
if(EXISTS /usr/bin/python3)
  execute_process(COMMAND /usr/bin/python3 -c "import sys; print(f'lib/python3.{sys.version_info[1]}/dist-packages')"
    OUTPUT_VARIABLE GRANHEAT_PYTHON_SITE OUTPUT_STRIP_TRAILING_WHITESPACE)
endif()
set(GRANHEAT_PYTHON_INSTALL_DIR "${GRANHEAT_PYTHON_SITE}" CACHE STRING
    "Where cmake --install puts the granheat Python package (relative to the prefix)")
install(DIRECTORY python/granheat DESTINATION ${GRANHEAT_PYTHON_INSTALL_DIR} PATTERN __pycache__ EXCLUDE)
# The configs (PREFIX/share/granheat/configs: default.toml and scenarios/) and
# the documentation (PREFIX/share/doc/granheat: the READMEs and docs/).
install(DIRECTORY configs/ DESTINATION ${CMAKE_INSTALL_DATADIR}/granheat/configs)
install(FILES README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(FILES python/README.md DESTINATION ${CMAKE_INSTALL_DOCDIR} RENAME python_README.md)
install(DIRECTORY docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR})

# MPI batch: only src/app/batch_mpi.cpp sees mpi.h, only granheat links MPI
# (the modules, the tests and the rest stay MPI-free; HDF5 stays serial).
string(TOUPPER "${GRANHEAT_MPI}" GRANHEAT_MPI_MODE)
set(GRANHEAT_MPI_ENABLED OFF)
if(GRANHEAT_MPI_MODE STREQUAL "ON")
  find_package(MPI REQUIRED COMPONENTS CXX)
  set(GRANHEAT_MPI_ENABLED ON)
elseif(GRANHEAT_MPI_MODE STREQUAL "AUTO" AND (GRANHEAT_SANITIZE OR GRANHEAT_FUZZ))
  # OpenMPI's own allocations at MPI_Init are reported by LeakSanitizer.
  message(STATUS "GRANHEAT_MPI=AUTO: off in sanitizer / fuzzer builds (OpenMPI trips LeakSanitizer)")
elseif(GRANHEAT_MPI_MODE STREQUAL "AUTO")
  find_package(MPI QUIET COMPONENTS CXX)
  if(MPI_CXX_FOUND)
    set(GRANHEAT_MPI_ENABLED ON)
  else()
    message(STATUS "GRANHEAT_MPI=AUTO: no MPI found (Debian: libopenmpi-dev openmpi-bin), "
                   "building without the MPI batch mode")
  endif()
elseif(NOT GRANHEAT_MPI_MODE STREQUAL "OFF")
  message(FATAL_ERROR "GRANHEAT_MPI must be AUTO, ON or OFF, got '${GRANHEAT_MPI}'")
endif()
if(GRANHEAT_MPI_ENABLED)
  message(STATUS "MPI batch mode: ON (MPI ${MPI_CXX_VERSION}, launcher ${MPIEXEC_EXECUTABLE})")
  add_library(granheat_mpi STATIC ${PROJECT_SOURCE_DIR}/src/app/batch_mpi.cpp)
  target_link_libraries(granheat_mpi PUBLIC granheat_core PRIVATE MPI::MPI_CXX)
  target_compile_options(granheat_mpi PRIVATE ${GRANHEAT_WARNINGS})
  target_link_libraries(granheat PRIVATE granheat_mpi)
  target_compile_definitions(granheat PRIVATE GRANHEAT_HAVE_MPI)
endif()

if(GRANHEAT_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  file(GLOB GRANHEAT_TEST_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/tests/*.cpp)
  add_executable(granheat_tests ${GRANHEAT_TEST_SOURCES})
  target_link_libraries(granheat_tests PRIVATE granheat_core GTest::gtest GTest::gtest_main)
  target_compile_options(granheat_tests PRIVATE ${GRANHEAT_WARNINGS})
  target_compile_definitions(granheat_tests PRIVATE
    GRANHEAT_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    GRANHEAT_BINARY="$<TARGET_FILE:granheat>")
  if(GRANHEAT_MPI_ENABLED)
    # The MPI batch test runs granheat under this launcher (no MPI linked here).
    target_compile_definitions(granheat_tests PRIVATE GRANHEAT_MPIEXEC="${MPIEXEC_EXECUTABLE}")
  endif()
  add_dependencies(granheat_tests granheat)
  # Each test file has its own helpers in an anonymous namespace, often under
  # the same names (small_config, ...): the tests never build as unity files
  # (CMAKE_UNITY_BUILD, which .ci/gates uses for the library).
  set_target_properties(granheat_tests PROPERTIES UNITY_BUILD OFF)
  # The headers most test files include, precompiled once (for the sanitize
  # gate, docs/quality_gates.md). Off by default, so that the normal build
  # still catches a missing include.
  option(GRANHEAT_TESTS_PCH "Precompile the tests' common headers" OFF)
  if(GRANHEAT_TESTS_PCH)
    target_precompile_headers(granheat_tests PRIVATE
      <gtest/gtest.h> <Eigen/Dense> <algorithm> <cmath> <filesystem> <random> <string> <vector>
      ${PROJECT_SOURCE_DIR}/include/granheat/app/simulation.hpp)
  endif()
  gtest_discover_tests(granheat_tests DISCOVERY_TIMEOUT 60)
  # Each module includes only the modules below it, and those its target links.
  add_test(NAME Layers.DependencyDirection
    COMMAND sh ${PROJECT_SOURCE_DIR}/scripts/check_layers.sh ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}/granheat_layers.txt)
  # The validation report's numerics (validation/granheat_report), with Debian's
  # interpreter: it has numpy, scipy and h5py (the first python3 on PATH may not).
  if(EXISTS /usr/bin/python3)
    add_test(NAME ValidationReport.PythonUnitTests
      COMMAND /usr/bin/python3 -m unittest discover -s ${PROJECT_SOURCE_DIR}/validation/tests
      WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}/validation)
    # The Python package (python/granheat) on outputs this build's granheat
    # writes, and the README's Python quick start.
    add_test(NAME PythonPackage.UnitTests
      COMMAND /usr/bin/python3 -m unittest discover -s ${PROJECT_SOURCE_DIR}/python/tests
      WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
    set_tests_properties(PythonPackage.UnitTests PROPERTIES
      ENVIRONMENT "GRANHEAT_BINARY=$<TARGET_FILE:granheat>;MPLBACKEND=Agg")
  endif()
  # cmake --install into a temporary prefix: the installed binary checks the
  # installed default config, Debian's python3 imports the installed package.
  add_test(NAME Install.PrefixHoldsBinaryConfigsDocsAndPythonPackage
    COMMAND bash ${PROJECT_SOURCE_DIR}/tests/check_install.sh ${PROJECT_BINARY_DIR} ${GRANHEAT_PYTHON_INSTALL_DIR})
  set_tests_properties(Install.PrefixHoldsBinaryConfigsDocsAndPythonPackage PROPERTIES SKIP_RETURN_CODE 77)
  # OUT.xdmf as meshio reads it (skipped where meshio or h5py is missing).
  if(EXISTS /usr/bin/python3)
    add_test(NAME Xdmf.MeshioReadsTheSnapshots
      COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/check_xdmf_meshio.py $<TARGET_FILE:granheat>
              ${PROJECT_SOURCE_DIR}/configs/default.toml)
    set_tests_properties(Xdmf.MeshioReadsTheSnapshots PROPERTIES SKIP_RETURN_CODE 77)
  endif()
  if(GRANHEAT_SIMD_X86)
    add_test(NAME SimdKernels.ShareNoInlineCode
      COMMAND sh ${PROJECT_SOURCE_DIR}/tests/check_simd_objects.sh "$<TARGET_OBJECTS:granheat_module_forces>"
      COMMAND_EXPAND_LISTS)
  endif()
  # Optimised GCC builds (the default one) vectorize every contact-law
  # kernel; the sanitizer and fuzzer builds (-O1) do not try.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_BUILD_TYPE MATCHES "^(Release|RelWithDebInfo)$"
     AND NOT GRANHEAT_SANITIZE)
    add_test(NAME SimdKernels.LawsAreVectorized
      COMMAND sh ${PROJECT_SOURCE_DIR}/tests/check_simd_vectorized.sh "$<TARGET_OBJECTS:granheat_module_forces>"
      COMMAND_EXPAND_LISTS)
  endif()
endif()

# ---------------------------------------------------------------------------
# Fuzzers (owned by build/CI; see fuzz/README.md)
# libFuzzer targets; needs clang (-DCMAKE_CXX_COMPILER=clang++
# -DCMAKE_C_COMPILER=clang). They link granheat_fuzz_subject, the sources
# they exercise (the config parser and the HDF5 reader, with what those
# call), instrumented for coverage + ASan + UBSan so that the fuzzers see
# into all of it; building only these keeps the fuzz gate short. A new dependency of these sources shows as an
# undefined reference when the fuzzers link: add its source here.
# ---------------------------------------------------------------------------
option(GRANHEAT_FUZZ "Build the libFuzzer targets in fuzz/ (clang only)" OFF)
if(GRANHEAT_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "GRANHEAT_FUZZ=ON needs clang: configure with "
                        "-DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang")
  endif()
  add_library(granheat_fuzz_subject STATIC
    ${PROJECT_SOURCE_DIR}/src/scenario/config.cpp
    ${PROJECT_SOURCE_DIR}/src/scenario/derived.cpp
    ${PROJECT_SOURCE_DIR}/src/scenario/packing_file.cpp
    ${PROJECT_SOURCE_DIR}/src/io/lammps_data.cpp
    ${PROJECT_SOURCE_DIR}/src/io/atomic_file.cpp
    ${PROJECT_SOURCE_DIR}/src/state/particles.cpp
    ${PROJECT_SOURCE_DIR}/src/contact/restitution.cpp
    ${PROJECT_SOURCE_DIR}/src/io/hdf5_file.cpp)
  granheat_library_settings(granheat_fuzz_subject)
  # HDF5 public: the HDF5 fuzzer and the seed generator call libhdf5 too.
  target_link_libraries(granheat_fuzz_subject PUBLIC granheat_module_core ${HDF5_C_LIBRARIES}
    PRIVATE tomlplusplus::tomlplusplus)
  target_include_directories(granheat_fuzz_subject SYSTEM PUBLIC ${HDF5_C_INCLUDE_DIRS})
  set(GRANHEAT_FUZZ_FLAGS -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer -g)
  target_compile_options(granheat_fuzz_subject PUBLIC -fsanitize=fuzzer-no-link ${GRANHEAT_FUZZ_FLAGS})
  target_link_options(granheat_fuzz_subject PUBLIC -fsanitize=address,undefined)
  file(GLOB GRANHEAT_FUZZ_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/fuzz/fuzz_*.cpp)
  foreach(fuzz_src ${GRANHEAT_FUZZ_SOURCES})
    get_filename_component(fuzz_name ${fuzz_src} NAME_WE)
    add_executable(${fuzz_name} ${fuzz_src})
    target_link_libraries(${fuzz_name} PRIVATE granheat_fuzz_subject)
    target_compile_options(${fuzz_name} PRIVATE ${GRANHEAT_WARNINGS} -fsanitize=fuzzer)
    target_link_options(${fuzz_name} PRIVATE -fsanitize=fuzzer)
  endforeach()
  # Seed generator for fuzz/corpus/hdf5 (not a fuzzer; plain executable).
  add_executable(make_hdf5_seeds ${PROJECT_SOURCE_DIR}/fuzz/make_hdf5_seeds.cpp)
  target_link_libraries(make_hdf5_seeds PRIVATE granheat_fuzz_subject)
  target_compile_options(make_hdf5_seeds PRIVATE ${GRANHEAT_WARNINGS})
endif()
# --------------------------- end of fuzzers block --------------------------

# ---------------------------------------------------------------------------
# Benchmarks (owned by bench; see docs/bench.md)
# granheat_bench: granheat on the peers' common DEM problem, one variant per
# call; bench/run.sh runs it side by side with LAMMPS and LIGGGHTS (and
# granheat_host_probe, the cores' speed). Built by default (Release is the
# default build type).
# ---------------------------------------------------------------------------
option(GRANHEAT_BENCH "Build the benchmark executable granheat_bench" ON)
if(GRANHEAT_BENCH)
  add_executable(granheat_bench ${PROJECT_SOURCE_DIR}/bench/granheat_bench.cpp)
  target_link_libraries(granheat_bench PRIVATE granheat_core CLI11::CLI11)
  target_compile_definitions(granheat_bench PRIVATE GRANHEAT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_compile_options(granheat_bench PRIVATE ${GRANHEAT_WARNINGS})
  # granheat_host_probe: the core's speed right now (contention by other guests),
  # and with --sync what an OpenMP fork/join and a barrier cost.
  add_executable(granheat_host_probe ${PROJECT_SOURCE_DIR}/bench/host_probe.cpp)
  target_compile_options(granheat_host_probe PRIVATE ${GRANHEAT_WARNINGS})
  target_link_libraries(granheat_host_probe PRIVATE OpenMP::OpenMP_CXX)
endif()
# --------------------------- end of benchmarks block -----------------------
