# libFuzzer targets (-DCLOSEUP_FUZZ=ON with clang; scripts/fuzz.sh builds and
# runs them). The readers are compiled with coverage and sanitizers, so
# coverage guides the fuzzers through them; GDCM, teem, zlib and niftilib are
# prebuilt and not instrumented (ASan still checks the memory they touch).
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "CLOSEUP_FUZZ needs clang: configure with CC=clang-14 CXX=clang++-14")
endif()

set(CLOSEUP_FUZZ_SANITIZERS -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g)

# The fuzzed sources, compiled once more with coverage and sanitizers. Only
# what the readers need (the io layer and the session's scene files), so a half-finished
# renderer or CLI file never stops the fuzzers from building. A source that
# does not exist yet is left out, and so is every target that needs it.
set(CLOSEUP_FUZZ_IO_SOURCES core/error core/volume io/volume_io io/nrrd_io io/nrrd_teem_guards io/nrrd_teem_messages
    io/dicom/data_set io/dicom/pixel_data
    io/dicom/codestream io/dicom/series io/suv io/transform_io io/nifti_io io/file_io)
set(CLOSEUP_FUZZ_SESSION_SOURCES scene/session scene/scene scene/camera scene/transfer_function scene/window_preset)
set(io_sources "")
foreach(s ${CLOSEUP_FUZZ_IO_SOURCES} ${CLOSEUP_FUZZ_SESSION_SOURCES})
  if(EXISTS ${CMAKE_SOURCE_DIR}/host/${s}.cpp)
    list(APPEND io_sources ${CMAKE_SOURCE_DIR}/host/${s}.cpp)
  endif()
endforeach()
add_library(closeup_fuzz_host STATIC ${io_sources})
target_compile_options(closeup_fuzz_host PRIVATE -fsanitize=fuzzer-no-link ${CLOSEUP_FUZZ_SANITIZERS})
target_include_directories(closeup_fuzz_host SYSTEM PUBLIC ${GDCM_INCLUDE_DIR} ${TEEM_INCLUDE_DIR})
target_include_directories(closeup_fuzz_host PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(closeup_fuzz_host PUBLIC closeup_warnings closeup_nifti nlohmann_json::nlohmann_json
                      ${GDCM_MSFF_LIBRARY} ${GDCM_DSED_LIBRARY} ${GDCM_COMMON_LIBRARY} ${TEEM_LIBRARY} ZLIB::ZLIB)

function(closeup_fuzzer name)
  foreach(dep ${ARGN})
    if(NOT EXISTS ${CMAKE_SOURCE_DIR}/${dep})
      message(STATUS "fuzz: ${name} left out (${dep} does not exist yet)")
      return()
    endif()
  endforeach()
  add_executable(${name} ${CMAKE_CURRENT_SOURCE_DIR}/${name}.cpp)
  target_link_libraries(${name} PRIVATE closeup_fuzz_host)
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer ${CLOSEUP_FUZZ_SANITIZERS})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
endfunction()

# name, then the sources (other than this folder's) it needs.
closeup_fuzzer(nrrd_fuzz host/io/nrrd_io.cpp host/io/nifti_io.cpp)
closeup_fuzzer(dicom_fuzz host/io/dicom/series.cpp host/io/nifti_io.cpp)
closeup_fuzzer(dicom_assembly_fuzz host/io/dicom/series.cpp host/io/nifti_io.cpp)
closeup_fuzzer(transform_fuzz host/io/transform_io.cpp host/io/nifti_io.cpp)
closeup_fuzzer(nifti_fuzz host/io/nifti_io.cpp)
closeup_fuzzer(session_fuzz host/scene/session.cpp host/scene/scene.cpp host/scene/camera.cpp host/scene/transfer_function.cpp)
