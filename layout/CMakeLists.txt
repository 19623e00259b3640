# Screen domain: Box2D force layout, fans, shadows. Plain C++, no OpenCL, no GL.
set(CLOSEUP_LAYOUT_SOURCES
)
if(CLOSEUP_LAYOUT_SOURCES)
  add_library(closeup_layout STATIC ${CLOSEUP_LAYOUT_SOURCES})
else()
  add_library(closeup_layout INTERFACE)
endif()
