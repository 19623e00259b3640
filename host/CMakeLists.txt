# The host in layers, each a library that links only the layers below it
# (closeup_layer, top-level CMakeLists.txt, makes a wrong-way include fail):
#
#   core     error type, the Volume
#   io       loaders and writers: NIfTI, NRRD, DICOM, transforms, images, GIF, SUV
#   scene    scene, session file, cameras, closeup geometry, display defaults, TFs
#   analysis quantitation (SUVmax, SUVpeak, MTV, TLG), hotspots, reports
#   gpu      OpenCL runtime, device volumes, parameter layout, the passes
#   frame    the frame renderer (passes in order) and text
#   phantom  the built-in phantom, the demo scene, analytic test volumes
#   app      the command line (links ui/, the viewer, for `closeup view`:
#            ui uses host and layout, and nothing in host below app sees ui)

add_library(closeup_core STATIC core/error.cpp core/volume.cpp)
target_link_libraries(closeup_core PUBLIC closeup_kernel_shared PRIVATE closeup_warnings)
closeup_layer(closeup_core host/core)

# GDCM (DICOM), niftilib and teem (NRRD) found directly (their CMake files are broken on Debian 12).
find_path(GDCM_INCLUDE_DIR gdcmImageReader.h PATH_SUFFIXES gdcm-3.0 REQUIRED)
find_library(GDCM_MSFF_LIBRARY gdcmMSFF REQUIRED)
find_library(GDCM_DSED_LIBRARY gdcmDSED REQUIRED)
find_library(GDCM_COMMON_LIBRARY gdcmCommon REQUIRED)
find_path(TEEM_INCLUDE_DIR teem/nrrd.h REQUIRED)
find_library(TEEM_LIBRARY teem REQUIRED)
find_package(GIF REQUIRED)  # the cine's GIF writer
add_library(closeup_io STATIC io/nifti_io.cpp io/nrrd_io.cpp io/nrrd_teem_guards.cpp io/nrrd_teem_messages.cpp io/dicom/data_set.cpp io/dicom/pixel_data.cpp
            io/dicom/codestream.cpp io/dicom/series.cpp io/volume_io.cpp io/transform_io.cpp io/image_io.cpp io/suv.cpp io/file_io.cpp
            io/gif_writer.cpp)
target_link_libraries(closeup_io PUBLIC closeup_core PRIVATE closeup_warnings closeup_nifti ${CMAKE_DL_LIBS}
                      ${GDCM_MSFF_LIBRARY} ${GDCM_DSED_LIBRARY} ${GDCM_COMMON_LIBRARY} ${TEEM_LIBRARY} ZLIB::ZLIB GIF::GIF)
# OpenImageIO brings ~260 shared libraries whose relocation was most of a
# start before main(): image_io loads it as this module at its first use,
# from the executable's folder or this build folder.
add_library(closeup_image_oiio MODULE io/image_oiio.cpp)
target_link_libraries(closeup_image_oiio PRIVATE PkgConfig::OIIO closeup_warnings)
set_target_properties(closeup_image_oiio PROPERTIES PREFIX "" LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
target_compile_definitions(closeup_io PRIVATE CLOSEUP_MODULE_DIR="${CMAKE_BINARY_DIR}")
add_dependencies(closeup_io closeup_image_oiio)
target_include_directories(closeup_io SYSTEM PRIVATE ${GDCM_INCLUDE_DIR} ${TEEM_INCLUDE_DIR})
closeup_layer(closeup_io host/io)

add_library(closeup_scene STATIC scene/scene.cpp scene/session.cpp scene/camera.cpp scene/closeup_geometry.cpp
            scene/display.cpp scene/transfer_function.cpp scene/window_preset.cpp scene/twins.cpp scene/response_table.cpp)
target_link_libraries(closeup_scene PUBLIC closeup_core closeup_kernel_shared PRIVATE closeup_io closeup_warnings nlohmann_json::nlohmann_json)
closeup_layer(closeup_scene host/scene)

pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
# The cine's MP4 writer (H.264) through FFmpeg's libraries.
pkg_check_modules(LIBAV REQUIRED IMPORTED_TARGET libavcodec libavformat libavutil libswscale)
add_library(closeup_analysis STATIC analysis/quantitation.cpp analysis/basins.cpp analysis/closeup_table.cpp
            analysis/hotspots.cpp analysis/study_identifiers.cpp analysis/report_pdf.cpp
            analysis/secondary_capture.cpp analysis/animation.cpp analysis/mp4_writer.cpp
            analysis/response.cpp)
target_link_libraries(closeup_analysis PUBLIC closeup_scene closeup_io closeup_core PRIVATE closeup_warnings
                      PkgConfig::CAIRO PkgConfig::LIBAV
                      ${GDCM_MSFF_LIBRARY} ${GDCM_DSED_LIBRARY} ${GDCM_COMMON_LIBRARY})
target_include_directories(closeup_analysis SYSTEM PRIVATE ${GDCM_INCLUDE_DIR})
closeup_layer(closeup_analysis host/analysis)

# Registration is the one ITK user, in its own library (ITK's templates
# compile slowly): only the command line and its tests link it.
find_package(ITK REQUIRED COMPONENTS ITKRegistrationMethodsv4 ITKOptimizersv4 ITKMetricsv4 ITKTransform
             ITKSpatialObjects ITKImageGrid ITKSmoothing ITKCommon)
add_library(closeup_registration STATIC analysis/registration.cpp)
target_link_libraries(closeup_registration PUBLIC closeup_core PRIVATE closeup_warnings ${ITK_LIBRARIES})
target_include_directories(closeup_registration SYSTEM PRIVATE ${ITK_INCLUDE_DIRS})
closeup_layer(closeup_registration host/analysis)

# Kernel sources are embedded in the binary so build/closeup runs from any
# directory; the runtime resolves their #include "shared/..." from the same table.
set(CLOSEUP_KERNEL_CPP ${CMAKE_BINARY_DIR}/generated/kernel_sources.cpp)
add_custom_command(
  OUTPUT ${CLOSEUP_KERNEL_CPP}
  COMMAND ${CMAKE_COMMAND} -DOUT=${CLOSEUP_KERNEL_CPP} -DROOT=${CMAKE_SOURCE_DIR}/kernels
          -P ${PROJECT_SOURCE_DIR}/cmake/embed_kernels.cmake
  DEPENDS ${CLOSEUP_KERNEL_FILES} ${PROJECT_SOURCE_DIR}/cmake/embed_kernels.cmake
  COMMENT "Embedding OpenCL kernels")
add_library(closeup_gpu STATIC gpu/cl_runtime.cpp gpu/device_volumes.cpp gpu/param_layout.cpp gpu/overview_pass.cpp
            gpu/closeup_pass.cpp gpu/composite_pass.cpp gpu/closeup_atlas.cpp gpu/sample_counters.cpp gpu/program_cache.cpp ${CLOSEUP_KERNEL_CPP})
target_link_libraries(closeup_gpu PUBLIC closeup_scene closeup_kernel_shared OpenCL::OpenCL PRIVATE closeup_io closeup_warnings)
target_compile_definitions(closeup_gpu PUBLIC CL_TARGET_OPENCL_VERSION=120)
closeup_layer(closeup_gpu host/gpu)

add_library(closeup_frame STATIC frame/frame.cpp frame/frame_passes.cpp frame/displays.cpp frame/scene_volumes.cpp frame/layout_pass.cpp frame/decorations.cpp
            frame/labels.cpp frame/text_overlay.cpp frame/orientation.cpp frame/cine.cpp
            frame/frame_stats.cpp)
target_link_libraries(closeup_frame PUBLIC closeup_gpu closeup_io closeup_layout closeup_analysis PRIVATE closeup_warnings PkgConfig::FREETYPE)
closeup_layer(closeup_frame host/frame)

add_library(closeup_phantom STATIC phantom/phantom.cpp phantom/follow_up.cpp phantom/demo_scene.cpp phantom/test_volumes.cpp)
find_package(Threads REQUIRED)  # the phantom generates its slices on every core
target_link_libraries(closeup_phantom PUBLIC closeup_scene closeup_io PRIVATE closeup_warnings Threads::Threads)
closeup_layer(closeup_phantom host/phantom)

add_library(closeup_app STATIC app/cli.cpp app/cli_args.cpp app/cmd_measure.cpp app/cmd_hotspots.cpp app/cmd_report.cpp
            app/cmd_cine.cpp app/cmd_compare.cpp)
target_link_libraries(closeup_app PUBLIC closeup_frame closeup_phantom closeup_registration closeup_ui PRIVATE closeup_warnings)
closeup_layer(closeup_app host/app)

add_executable(closeup app/main.cpp)
target_link_libraries(closeup PRIVATE closeup_app closeup_warnings)
set_target_properties(closeup PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
