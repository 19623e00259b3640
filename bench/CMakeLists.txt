# closeup-bench: benchmarks that print figures and save CSV (they use the
# double-precision reference from tests/reference for their error columns).
add_executable(closeup-bench bench_main.cpp bench_common.cpp bench_overview.cpp bench_closeups.cpp bench_layout.cpp bench_insert.cpp
               bench_interaction.cpp bench_accuracy.cpp bench_accuracy_closeups.cpp bench_table1.cpp
               bench_follow_up.cpp)
target_link_libraries(closeup-bench PRIVATE closeup_app closeup_reference closeup_warnings)
target_include_directories(closeup-bench PRIVATE ${CMAKE_SOURCE_DIR})
set_target_properties(closeup-bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
target_compile_definitions(closeup-bench PRIVATE CLOSEUP_SOURCE_DIR="${CMAKE_SOURCE_DIR}")  # accuracy and table1 run bench/plot_*.py
