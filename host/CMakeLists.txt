# Host library: OpenCL runtime, volumes and their I/O, passes, sessions, CLI.
set(CLOSEUP_KERNEL_CPP ${CMAKE_BINARY_DIR}/generated/kernel_sources.cpp)
add_custom_command(
  OUTPUT ${CLOSEUP_KERNEL_CPP}
  COMMAND ${CMAKE_COMMAND} -DOUT=${CLOSEUP_KERNEL_CPP} -DROOT=${CMAKE_SOURCE_DIR}/kernels
          -P ${PROJECT_SOURCE_DIR}/cmake/embed_kernels.cmake
  DEPENDS ${CLOSEUP_KERNEL_FILES} ${PROJECT_SOURCE_DIR}/cmake/embed_kernels.cmake
  COMMENT "Embedding OpenCL kernels")

add_library(closeup_host STATIC
  error.cpp
  volume.cpp
  nifti_io.cpp
  volume_io.cpp
  nrrd_io.cpp
  dicom_io.cpp
  suv.cpp
  transform_io.cpp
  cl_runtime.cpp
  phantom.cpp
  camera.cpp
  device_volumes.cpp
  overview_pass.cpp
  param_layout.cpp
  scene.cpp
  session.cpp
  image_io.cpp
  display.cpp
  closeup_geometry.cpp
  transfer_function.cpp
  closeup_pass.cpp
  text_overlay.cpp
  frame.cpp
  demo_scene.cpp
  cli_args.cpp
  cli.cpp
  ${CLOSEUP_KERNEL_CPP}
)
target_link_libraries(closeup_host PUBLIC closeup_warnings OpenCL::OpenCL PkgConfig::OIIO closeup_nifti
                      nlohmann_json::nlohmann_json closeup_layout)
target_compile_definitions(closeup_host PUBLIC CL_TARGET_OPENCL_VERSION=120)
# GDCM (DICOM) found directly, like niftilib; bzip2 for NRRD.
find_path(GDCM_INCLUDE_DIR gdcmImageReader.h PATH_SUFFIXES gdcm-3.0 REQUIRED)
find_library(GDCM_MSFF_LIBRARY gdcmMSFF REQUIRED)
find_library(GDCM_DSED_LIBRARY gdcmDSED REQUIRED)
find_library(GDCM_COMMON_LIBRARY gdcmCommon REQUIRED)
find_package(BZip2 REQUIRED)
target_include_directories(closeup_host SYSTEM PUBLIC ${GDCM_INCLUDE_DIR})
target_link_libraries(closeup_host PUBLIC ${GDCM_MSFF_LIBRARY} ${GDCM_DSED_LIBRARY} ${GDCM_COMMON_LIBRARY}
                      BZip2::BZip2 ZLIB::ZLIB)

add_executable(closeup main.cpp)
target_link_libraries(closeup PRIVATE closeup_host)
set_target_properties(closeup PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
