// The window's GL context as an OpenCL context needs it for
// cl_khr_gl_sharing (GLX: the GLXContext and the X11 Display). Kept apart
// because it is the one place that sees GLFW's native X11/GLX handles.
#pragma once

#include "host/gpu/cl_runtime.h"

struct GLFWwindow;

namespace closeup::ui {

// Zero handles where GLFW has no GLX context for the window.
GlShare gl_share_of(GLFWwindow* window);

}  // namespace closeup::ui
