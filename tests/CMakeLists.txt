find_package(GTest REQUIRED)

# The test helpers (tests/*.h) as a layer of their own: a test sees them and
# the headers of the layers it links, nothing else.
add_library(closeup_test_support INTERFACE)
closeup_layer(closeup_test_support tests)
target_link_libraries(closeup_test_support INTERFACE GTest::gtest)

# One executable per area, each run as one ctest entry with its own PoCL
# kernel cache (PoCL's cache can break when processes share it), or its
# family's (closeup_cache_family below).
#   closeup_test(NAME SOURCE... LINKS LAYER... [ARGS ARG...])
# A test links only the layers it tests (and what those link): a layout
# test links closeup_layout, never OpenCL, GDCM or ImGui. Without LINKS it
# links the whole program (closeup_app).
function(closeup_test name)
  cmake_parse_arguments(T "" "" "LINKS;ARGS" ${ARGN})
  set(sources ${T_UNPARSED_ARGUMENTS})
  if(NOT T_LINKS)
    set(T_LINKS closeup_app)
  endif()
  # Development only: several people share one checkout, so a test whose
  # sources are not written yet can be left out (OFF in CI and by default).
  if(CLOSEUP_DEV_SKIP_MISSING)
    foreach(src ${sources})
      if(NOT EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${src})
        message(STATUS "skipping ${name}: ${src} missing")
        return()
      endif()
    endforeach()
  endif()
  add_executable(${name} ${sources})
  target_link_libraries(${name} PRIVATE ${T_LINKS} closeup_test_support closeup_warnings GTest::gtest_main)
  add_test(NAME ${name} COMMAND ${name} ${T_ARGS})
  set_tests_properties(${name} PROPERTIES
    ENVIRONMENT "POCL_CACHE_DIR=${CMAKE_BINARY_DIR}/pocl-cache/${name};CLOSEUP_SOURCE_DIR=${CMAKE_SOURCE_DIR}"
    TIMEOUT 900)
endfunction()

# GDCM for the tests that write DICOM files themselves (tests/dicom_writer.h).
function(closeup_test_gdcm name)
  target_include_directories(${name} SYSTEM PRIVATE ${GDCM_INCLUDE_DIR})
  target_link_libraries(${name} PRIVATE ${GDCM_MSFF_LIBRARY} ${GDCM_DSED_LIBRARY} ${GDCM_COMMON_LIBRARY})
endfunction()

# The kernel tests run a second time with code generated for an AVX2 CPU
# without AVX-512 (PoCL's "pthread-haswell" device: Debian's PoCL 3.1 picks
# its kernel library variant from POCL_KERNELLIB_NAME; POCL_LLVM_CPU_NAME is
# set too for PoCL builds that read it), where the packet width is 8. Only
# where this CPU can run AVX2 code.
file(READ /proc/cpuinfo CLOSEUP_CPUINFO)
find_file(CLOSEUP_POCL_AVX2_LIB kernel-x86_64-pc-linux-gnu-avx2.bc PATHS /usr/share/pocl NO_DEFAULT_PATH)
if(CLOSEUP_CPUINFO MATCHES " avx2 " AND CLOSEUP_POCL_AVX2_LIB)
  set(CLOSEUP_AVX2_TWINS ON)
endif()
#   closeup_avx2_twin(NAME [ARG...]): the twin runs NAME with ARGs.
function(closeup_avx2_twin name)
  if(TARGET ${name} AND CLOSEUP_AVX2_TWINS)
    add_test(NAME ${name}_avx2 COMMAND ${name} ${ARGN})
    set_tests_properties(${name}_avx2 PROPERTIES
      ENVIRONMENT "POCL_CACHE_DIR=${CMAKE_BINARY_DIR}/pocl-cache/${name}_avx2;CLOSEUP_SOURCE_DIR=${CMAKE_SOURCE_DIR};POCL_KERNELLIB_NAME=avx2;POCL_LLVM_CPU_NAME=haswell"
      TIMEOUT 900)
  endif()
endfunction()

closeup_test(volume_test volume_test.cpp LINKS closeup_core)
closeup_test(overview_test overview_test.cpp LINKS closeup_gpu closeup_phantom closeup_reference)
closeup_test(closeups_test closeups_test.cpp LINKS closeup_frame closeup_phantom closeup_reference)
closeup_test(shading_test shading_test.cpp LINKS closeup_frame closeup_phantom closeup_reference)
closeup_test(param_layout_test param_layout_test.cpp LINKS closeup_gpu)
closeup_test(shared_math_test shared_math_test.cpp LINKS closeup_kernel_shared)
closeup_test(frame_test frame_test.cpp LINKS closeup_frame closeup_phantom)
closeup_test(registration_test registration_test.cpp LINKS closeup_analysis closeup_frame closeup_phantom)
closeup_test(scene_volumes_test scene_volumes_test.cpp LINKS closeup_frame closeup_phantom)
closeup_test(nifti_io_test nifti_io_test.cpp LINKS closeup_io closeup_nifti)
closeup_test(session_test session_test.cpp LINKS closeup_scene)
closeup_test(phantom_test phantom_test.cpp LINKS closeup_phantom)
closeup_test(follow_up_registration_test follow_up_registration_test.cpp)
closeup_test(response_test response_test.cpp)
closeup_test(nrrd_io_test nrrd_io_test.cpp LINKS closeup_io)
find_package(BZip2 REQUIRED)  # the test writes its own gzip and bzip2 data
target_link_libraries(nrrd_io_test PRIVATE BZip2::BZip2 ZLIB::ZLIB)
closeup_test(transform_io_test transform_io_test.cpp LINKS closeup_io)
closeup_test(dicom_io_test dicom_io_test.cpp LINKS closeup_io)
closeup_test_gdcm(dicom_io_test)
closeup_test(volume_io_test volume_io_test.cpp LINKS closeup_io)
closeup_test(file_io_test file_io_test.cpp LINKS closeup_io)
closeup_test(layout_test layout_test.cpp LINKS closeup_frame closeup_phantom)
closeup_test(fan_test fan_test.cpp LINKS closeup_layout)
closeup_test(shadow_test shadow_test.cpp LINKS closeup_layout)
closeup_test(label_placement_test label_placement_test.cpp LINKS closeup_layout)
closeup_test(frame_labels_test frame_labels_test.cpp LINKS closeup_frame closeup_phantom)
# The cases that build the kernels into empty caches of their own (every
# packet width, every CPU target: most of the program's tests' time) run as
# an entry of their own, beside the rest: some ten cold builds of every
# kernel, 724 s on the loaded machine, so a longer timeout.
set(CLOSEUP_CLI_COLD_BUILDS Cli.QuietFirstRunAtEveryPacketWidth:Cli.KernelsBuildWithoutWarningsOnEveryCpuTarget)
closeup_test(cli_test cli_test.cpp LINKS closeup_gpu closeup_phantom closeup_nifti
             ARGS --gtest_filter=-${CLOSEUP_CLI_COLD_BUILDS})
closeup_test_gdcm(cli_test)
if(TARGET cli_test)
  add_test(NAME cli_cold_builds_test COMMAND cli_test --gtest_filter=${CLOSEUP_CLI_COLD_BUILDS})
  set_tests_properties(cli_cold_builds_test PROPERTIES
    ENVIRONMENT "POCL_CACHE_DIR=${CMAKE_BINARY_DIR}/pocl-cache/cli_cold_builds_test;CLOSEUP_SOURCE_DIR=${CMAKE_SOURCE_DIR}"
    TIMEOUT 1800)
endif()
closeup_test(camera_test camera_test.cpp LINKS closeup_scene)
closeup_test(importance_test importance_test.cpp LINKS closeup_frame)
closeup_test(suv_test suv_test.cpp LINKS closeup_scene closeup_io)
closeup_test_gdcm(suv_test)
# Writes every PET vendor case of tests/pet_vendor_cases.h into a folder, one
# series per case, for `closeup series` (not a test).
add_executable(write_pet_cases write_pet_cases.cpp)
target_link_libraries(write_pet_cases PRIVATE closeup_test_support)
closeup_test_gdcm(write_pet_cases)
closeup_test(orientation_test orientation_test.cpp LINKS closeup_frame closeup_phantom)
closeup_test(closeup_display_test closeup_display_test.cpp LINKS closeup_frame closeup_phantom)
closeup_test(closeup_geometry_test closeup_geometry_test.cpp LINKS closeup_phantom)
closeup_test(transfer_function_test transfer_function_test.cpp LINKS closeup_scene)
closeup_test(viewer_controller_test viewer_controller_test.cpp LINKS closeup_ui closeup_phantom)
closeup_test(viewer_e2e_test viewer_e2e_test.cpp LINKS closeup_frame closeup_phantom)
closeup_test(stress_test stress_test.cpp LINKS closeup_frame closeup_phantom closeup_reference)
closeup_test(determinism_test determinism_test.cpp LINKS closeup_frame closeup_phantom)
closeup_test(exact_mip_test exact_mip_test.cpp LINKS closeup_gpu closeup_phantom closeup_reference)
closeup_test(stats_test stats_test.cpp LINKS closeup_frame closeup_phantom)
closeup_test(quantitation_test quantitation_test.cpp LINKS closeup_analysis closeup_frame closeup_phantom)
closeup_test(hotspots_test hotspots_test.cpp LINKS closeup_app)
closeup_test(report_test report_test.cpp LINKS closeup_app)
pkg_check_modules(LIBAV_TEST REQUIRED IMPORTED_TARGET libavcodec libavformat libavutil libswscale)
find_package(GIF REQUIRED)
closeup_test_gdcm(report_test)
target_link_libraries(report_test PRIVATE PkgConfig::OIIO PkgConfig::LIBAV_TEST GIF::GIF)
# Tests that read images with OpenImageIO themselves (the product loads it as
# a module: host/io/image_oiio.cpp).
target_link_libraries(frame_test PRIVATE PkgConfig::OIIO)
target_link_libraries(viewer_e2e_test PRIVATE PkgConfig::OIIO)
closeup_test(kill_test kill_test.cpp LINKS closeup_phantom)
# Their designated initialisers name only the fields a test sets
# (tests/test_scenes.h closeup_3d).
foreach(t shading_test stress_test quantitation_test)
  if(TARGET ${t})
    target_compile_options(${t} PRIVATE -Wno-missing-field-initializers)
  endif()
endforeach()
closeup_test(follow_up_reading_test follow_up_reading_test.cpp)
foreach(t cli_test viewer_e2e_test kill_test stats_test follow_up_reading_test)
  if(TARGET ${t})
    target_compile_definitions(${t} PRIVATE CLOSEUP_BINARY="$<TARGET_FILE:closeup>")
    add_dependencies(${t} closeup)
  endif()
endforeach()

foreach(t overview_test closeups_test shading_test frame_test param_layout_test stress_test closeup_display_test stats_test)
  closeup_avx2_twin(${t})
endforeach()
# cli_test is the command line's behaviour and builds the kernels on every
# CPU target itself (Cli.KernelsBuildWithoutWarningsOnEveryCpuTarget); its
# twin runs the cases that check what the kernels computed.
closeup_avx2_twin(cli_test --gtest_filter=Cli.RenderOverviewWritesImageAndRawOutputs:Cli.DicomPetWithSuvTagsReadsInSuv:Cli.SulAndSuvBsaFromTheOptionAndTheSession:Cli.WindowPresets)

# The kernel tests share a PoCL cache by family, one test of a family at a
# time (RESOURCE_LOCK: PoCL's cache can break when processes write it at
# once), so that a kernel that several tests build (the same source, build
# options and work-group size) is compiled once per family instead of once
# per test: compiling is most of a kernel test's time on a cold cache
# (stats_test: about 350 s cold, 11 s warm). A twin shares its test's family:
# PoCL's and the program cache's keys hold the device and its target, so a
# twin whose AVX2 target is this CPU's own finds its test's binaries, and
# elsewhere builds its own. Three families, so that ctest -j2 always has
# two to run from (and cli_cold_builds_test, whose caches are its own): the
# tests of every packet width, the frame's, and cli_test's.
#   closeup_cache_family(FAMILY TEST...): TEST and its twin join FAMILY.
function(closeup_cache_family family)
  foreach(t ${ARGN})
    foreach(u ${t} ${t}_avx2)
      if(TEST ${u})
        get_test_property(${u} ENVIRONMENT env)
        list(FILTER env EXCLUDE REGEX "^POCL_CACHE_DIR=")
        list(APPEND env "POCL_CACHE_DIR=${CMAKE_BINARY_DIR}/pocl-cache/${family}")
        set_tests_properties(${u} PROPERTIES ENVIRONMENT "${env}" RESOURCE_LOCK pocl-cache-${family})
      endif()
    endforeach()
  endforeach()
endfunction()

# closeup-bench table1 --quick at a tiny size: its rows print and its CSVs
# hold positive times (tests/bench_table1_smoke.py; a smoke test, no timing).
add_test(NAME bench_table1_smoke
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/bench_table1_smoke.py $<TARGET_FILE:closeup-bench>
                 ${CMAKE_BINARY_DIR}/bench_table1_smoke --size 64 --scale 0.25 --runs 1)
set_tests_properties(bench_table1_smoke PROPERTIES
  ENVIRONMENT "POCL_CACHE_DIR=${CMAKE_BINARY_DIR}/pocl-cache/bench_table1_smoke" TIMEOUT 300)
# closeup-bench layout --quick at a small size: quality rows, time rows, the
# fitted power laws and the CSV (tests/bench_layout_smoke.py; no timing).
add_test(NAME bench_layout_smoke
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/bench_layout_smoke.py $<TARGET_FILE:closeup-bench>
                 ${CMAKE_BINARY_DIR}/bench_layout_smoke --size 256 --scale 0.25 --runs 1)
set_tests_properties(bench_layout_smoke PROPERTIES
  ENVIRONMENT "POCL_CACHE_DIR=${CMAKE_BINARY_DIR}/pocl-cache/bench_layout_smoke" TIMEOUT 300)
# closeup-bench insert at a small size: its rows and CSV (tests/bench_insert_smoke.py; no timing).
add_test(NAME bench_insert_smoke
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/bench_insert_smoke.py $<TARGET_FILE:closeup-bench>
                 ${CMAKE_BINARY_DIR}/bench_insert_smoke --size 256 --scale 0.25 --runs 3)
set_tests_properties(bench_insert_smoke PROPERTIES
  ENVIRONMENT "POCL_CACHE_DIR=${CMAKE_BINARY_DIR}/pocl-cache/bench_insert_smoke" TIMEOUT 300)

closeup_cache_family(packets overview_test closeups_test shading_test stress_test stats_test determinism_test
                     exact_mip_test)
closeup_cache_family(frames frame_test closeup_display_test param_layout_test layout_test viewer_controller_test
                     viewer_e2e_test hotspots_test report_test kill_test frame_labels_test follow_up_reading_test
                     bench_table1_smoke bench_layout_smoke)
closeup_cache_family(cli cli_test)

# The libFuzzer targets (fuzz/, built with clang by scripts/fuzz.sh in
# build-fuzz) run for a short fixed time (5 s each: thousands of runs) in
# every test run and fail on any finding; `scripts/fuzz.sh 600` runs them
# longer. valgrind replays what the run added (FUZZ_VALGRIND=new):
# fuzz_valgrind below replays the committed corpora and the hostile files.
# It starts first (COST) when ctest has no times of earlier runs, as in a
# fresh clone: it builds build-fuzz, beside the kernel tests.
add_test(NAME fuzz_smoke COMMAND ${CMAKE_SOURCE_DIR}/scripts/fuzz.sh 5)
set_tests_properties(fuzz_smoke PROPERTIES ENVIRONMENT "FUZZ_VALGRIND=new" TIMEOUT 1800 COST 1000)

# The fuzz targets without libFuzzer (fuzz/replay.cmake), and valgrind over
# every committed corpus (fuzz/corpus/): it sees invalid reads and writes
# inside the uninstrumented libraries (GDCM's codecs, teem, niftilib) that
# the sanitizers of the fuzz build cannot.
include(${CMAKE_SOURCE_DIR}/fuzz/replay.cmake)
add_test(NAME fuzz_valgrind COMMAND ${CMAKE_SOURCE_DIR}/fuzz/valgrind.sh ${CMAKE_BINARY_DIR})
set_tests_properties(fuzz_valgrind PROPERTIES TIMEOUT 900)
