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
  cl_runtime.cpp
  camera.cpp
  device_volumes.cpp
  overview_pass.cpp
  param_layout.cpp
  image_io.cpp
  ${CLOSEUP_KERNEL_CPP}
)
target_link_libraries(closeup_host PUBLIC closeup_warnings OpenCL::OpenCL PkgConfig::OIIO closeup_nifti
                      nlohmann_json::nlohmann_json closeup_layout)
target_compile_definitions(closeup_host PUBLIC CL_TARGET_OPENCL_VERSION=120)

add_executable(closeup main.cpp)
target_link_libraries(closeup PRIVATE closeup_host)
set_target_properties(closeup PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
