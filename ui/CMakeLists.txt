# The interactive viewer (docs/design.md: "GLFW viewer: shows the shared image,
# turns input into edits of the scene"; may use host and layout). The
# controller, trackball, undo stack and replay reader are plain C++; only
# frame_texture, help_overlay and viewer_window see GLFW, GL and ImGui.
find_package(glfw3 REQUIRED)
find_package(OpenGL REQUIRED)
# Debian's Dear ImGui: one static library with the GLFW and OpenGL3
# backends and a pkg-config file, no CMake config.
pkg_check_modules(IMGUI REQUIRED IMPORTED_TARGET imgui)

add_library(closeup_ui STATIC controller.cpp trackball.cpp undo_stack.cpp replay.cpp frame_texture.cpp
            help_overlay.cpp viewer_window.cpp gl_share.cpp stats_overlay.cpp closeup_panel.cpp)
target_link_libraries(closeup_ui PUBLIC closeup_frame closeup_layout
                      PRIVATE closeup_warnings nlohmann_json::nlohmann_json glfw OpenGL::GL PkgConfig::IMGUI ${CMAKE_DL_LIBS})
closeup_layer(closeup_ui ui)
