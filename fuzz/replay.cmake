# The fuzz targets built with the ordinary compiler and fuzz/replay_main.cpp
# instead of libFuzzer (build/fuzz-replay/<target>_replay), so that valgrind
# can run them over the committed corpora (fuzz/corpus/<target>/): it sees
# what happens inside GDCM, its codecs, teem and niftilib, which
# AddressSanitizer does not instrument. Included from tests/CMakeLists.txt.
set(CLOSEUP_FUZZ_TARGETS nrrd_fuzz dicom_fuzz dicom_assembly_fuzz transform_fuzz nifti_fuzz session_fuzz)

# libFuzzer's FuzzedDataProvider is one header-only file shipped with clang;
# copied into the build tree so the rest of clang's include folder (its own
# stddef.h and intrinsics) stays out of the ordinary compiler's path.
find_file(CLOSEUP_FUZZED_DATA_PROVIDER FuzzedDataProvider.h
          PATHS /usr/lib/llvm-14/lib/clang/14.0.6/include/fuzzer /usr/lib/llvm-15/lib/clang/15.0.6/include/fuzzer
          NO_DEFAULT_PATH REQUIRED)
configure_file(${CLOSEUP_FUZZED_DATA_PROVIDER} ${CMAKE_BINARY_DIR}/fuzz-replay/include/fuzzer/FuzzedDataProvider.h COPYONLY)

foreach(t ${CLOSEUP_FUZZ_TARGETS})
  add_executable(${t}_replay ${CMAKE_SOURCE_DIR}/fuzz/${t}.cpp ${CMAKE_SOURCE_DIR}/fuzz/replay_main.cpp)
  target_link_libraries(${t}_replay PRIVATE closeup_scene closeup_io closeup_warnings closeup_nifti
                        nlohmann_json::nlohmann_json)
  target_include_directories(${t}_replay PRIVATE ${CMAKE_SOURCE_DIR})
  target_include_directories(${t}_replay SYSTEM PRIVATE ${CMAKE_BINARY_DIR}/fuzz-replay/include)
  set_target_properties(${t}_replay PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz-replay)
endforeach()
