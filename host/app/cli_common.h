// What the commands in cli.cpp and cmd_*.cpp share: the rendering options,
// the scene from SESSION.json or --volume arguments, the frame size check.
#pragma once

#include "host/app/cli_args.h"
#include "host/gpu/cl_runtime.h"
#include "host/scene/scene.h"

namespace closeup {

// --device, --packet, --verbose.
ClOptions cl_options(const CliArgs& a);
// The scene of a command that takes SESSION.json or --volume NAME=PATH ...
// --reference NAME [--transform NAME=FILE]; `cmd` names it in errors.
Scene scene_from_arguments(const CliArgs& a, const char* cmd);
// --suv bw|lbm|lbm-james|bsa into scene.suv (the session's "suv" key); a
// command that takes SESSION.json or --volume gets it from scene_from_arguments.
void apply_suv_option(const CliArgs& a, Scene& scene);
// Modality from a volume's name when its file says nothing ("FU_PET": PT).
Modality guess_modality(const std::string& name);
// Refuses an image size the device cannot hold.
void check_frame_fits(const DeviceInfo& d, int width, int height);

// The workflow commands (cmd_measure.cpp, cmd_hotspots.cpp, cmd_report.cpp, cmd_cine.cpp).
int cmd_measure(int argc, char** argv);
int cmd_hotspots(int argc, char** argv);
int cmd_report(int argc, char** argv);
int cmd_cine(int argc, char** argv);
int cmd_compare(int argc, char** argv);        // cmd_compare.cpp
// `closeup demo --follow-up --out DIR`: the phantom's baseline and follow-up,
// compared, rendered as the paired view (cmd_compare.cpp).
int demo_follow_up(const CliArgs& a, const std::string& dir);

}  // namespace closeup
