// Recorded input for `closeup view --replay EVENTS.jsonl`: one JSON object
// a line, in window pixels (input_event.h), e.g.
//   {"type":"double_click","x":512,"y":300}
//   {"type":"press","button":"left","x":10,"y":20,"mods":["ctrl"]}
//   {"type":"move","x":12,"y":20}
//   {"type":"release","button":"left","x":12,"y":20}
//   {"type":"scroll","x":100,"y":80,"dy":1,"mods":["shift"]}
//   {"type":"key","key":"Delete","mods":["ctrl"]}
//   {"type":"text","text":"lesion 1"}
//   {"type":"wait_frames","n":2}
// Blank lines are skipped. Buttons: left right middle; mods: shift ctrl alt.
#pragma once

#include <string>
#include <vector>

#include "ui/input_event.h"

namespace closeup::ui {

// Throws Error "<source>:<line>: <why>" at the first bad line.
std::vector<InputEvent> parse_replay(const std::string& text, const std::string& source);
// Reads and parses a replay file; Error names the file when it can't be read.
std::vector<InputEvent> load_replay(const std::string& path);

}  // namespace closeup::ui
