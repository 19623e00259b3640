# Screen domain: Box2D force layout, importance to size, fans, shadows,
# label placement, quality figures. Plain C++ (Box2D, GLM); no OpenCL, no GL, nothing from host/.
add_library(closeup_layout STATIC
  geometry.cpp
  layout.cpp
  neighbour_grid.cpp
  fan.cpp
  fan_order.cpp
  boundary_order.cpp
  shadow.cpp
  labels.cpp
  saliency.cpp
  quality.cpp
  layout_session.cpp
  scenes.cpp
)
target_link_libraries(closeup_layout PRIVATE closeup_warnings box2d::box2d)
closeup_layer(closeup_layout layout)
# Shadowed names are errors waiting to happen in the layout's nested loops.
target_compile_options(closeup_layout PRIVATE -Wshadow)
