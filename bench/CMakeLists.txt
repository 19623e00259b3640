# closeup-bench: benchmarks that print figures and save CSV (they use the
# double-precision reference from tests/reference for their error columns).
add_executable(closeup-bench bench_main.cpp bench_common.cpp bench_overview.cpp bench_closeups.cpp bench_layout.cpp)
target_link_libraries(closeup-bench PRIVATE closeup_host closeup_reference)
set_target_properties(closeup-bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
