cmake_minimum_required(VERSION 3.25)
project(closeup LANGUAGES CXX C)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(CLOSEUP_SANITIZE "Build with AddressSanitizer and UBSan" OFF)
option(CLOSEUP_TESTS "Build the GoogleTest suite" ON)
option(CLOSEUP_FUZZ "Build libFuzzer targets (needs clang)" OFF)
option(CLOSEUP_DEV_SKIP_MISSING "Leave out tests whose sources are missing (shared dev checkouts)" OFF)
option(CLOSEUP_WERROR "Warnings are errors in our own code (CI turns it on)" OFF)

# Warnings for our own code only; -ffp-contract=off so host-side float maths
# (the shared kernel functions compiled as C++) repeats exactly.
add_library(closeup_warnings INTERFACE)
target_compile_options(closeup_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wno-unused-parameter
                       -ffp-contract=off)
if(CLOSEUP_WERROR)
  target_compile_options(closeup_warnings INTERFACE -Werror)
endif()
if(CLOSEUP_SANITIZE)
  target_compile_options(closeup_warnings INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer)
  target_link_options(closeup_warnings INTERFACE -fsanitize=address,undefined)
endif()

find_package(OpenCL REQUIRED)
find_package(PkgConfig REQUIRED)
# OIIO's exported CMake target names /usr/include/opencv4 (absent without
# OpenCV): use its pkg-config file instead.
pkg_check_modules(OIIO REQUIRED IMPORTED_TARGET OpenImageIO)
pkg_check_modules(FREETYPE REQUIRED IMPORTED_TARGET freetype2)  # the labels' glyphs
find_package(box2d REQUIRED)
find_package(ZLIB REQUIRED)
find_package(nlohmann_json REQUIRED)

# niftilib's CMake config points at wrong paths on Debian 12: find it directly.
find_path(NIFTI_INCLUDE_DIR nifti2_io.h PATH_SUFFIXES nifti REQUIRED)
find_library(NIFTI2_LIBRARY nifti2 REQUIRED)
find_library(ZNZ_LIBRARY znz REQUIRED)
add_library(closeup_nifti INTERFACE)
target_include_directories(closeup_nifti SYSTEM INTERFACE ${NIFTI_INCLUDE_DIR})
target_link_libraries(closeup_nifti INTERFACE ${NIFTI2_LIBRARY} ${ZNZ_LIBRARY} ZLIB::ZLIB m)

# Kernel sources are embedded in the binary so build/closeup runs from any
# directory; the runtime resolves their #include "shared/..." from the same table.
file(GLOB CLOSEUP_KERNEL_FILES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/kernels/*.cl ${CMAKE_SOURCE_DIR}/kernels/*.h
     ${CMAKE_SOURCE_DIR}/kernels/shared/*.h)

# Layers (README "Layout of the code"). Each library sees only the headers of
# itself and of the layers it links: its include root is a folder of the
# build tree holding one link, <dir> -> the sources, so an #include across
# layers that its target does not declare fails to compile. There is no
# include path to the whole tree except for tests, benchmarks and fuzzers.
function(closeup_layer target dir)
  set(root ${CMAKE_BINARY_DIR}/layers/${target})
  get_filename_component(parent ${root}/${dir} DIRECTORY)
  file(MAKE_DIRECTORY ${parent})
  if(NOT IS_SYMLINK ${root}/${dir})
    file(CREATE_LINK ${CMAKE_SOURCE_DIR}/${dir} ${root}/${dir} SYMBOLIC)
  endif()
  get_target_property(type ${target} TYPE)
  if(type STREQUAL "INTERFACE_LIBRARY")
    target_include_directories(${target} INTERFACE ${root})
  else()
    target_include_directories(${target} PUBLIC ${root})
  endif()
endfunction()

# kernels/shared: the parameter structs and pure functions that host and
# kernels share (OpenCL C and C++).
add_library(closeup_kernel_shared INTERFACE)
closeup_layer(closeup_kernel_shared kernels/shared)

add_subdirectory(layout)
add_subdirectory(host)
add_subdirectory(ui)
add_subdirectory(tests/reference)  # closeup_reference, for tests and benchmarks
add_subdirectory(bench)
if(CLOSEUP_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(CLOSEUP_FUZZ)
  add_subdirectory(fuzz)
endif()
