# The double-precision CPU reference of every pass: tests compare kernels
# with it, benchmarks report their error against it. It derives cameras and
# closeup axes from docs/design.md itself, never from the host's code; it
# takes only the scene's types, the volume and the shown-volume record.
add_library(closeup_reference STATIC overview_reference.cpp closeup_reference.cpp)
target_link_libraries(closeup_reference PUBLIC closeup_scene closeup_gpu PRIVATE closeup_warnings)
closeup_layer(closeup_reference tests/reference)
