// The viewer's input as plain data: what the window turns GLFW callbacks
// into and what a replay file (replay.h) holds, in window pixels (x right,
// y down; the window's client area is the scene's image, so a window pixel
// is an image pixel). No GLFW or GL types, so the controller is testable
// without a window.
#pragma once

#include <string>

namespace closeup::ui {

enum class EventType { Press, Move, Release, DoubleClick, Scroll, Key, Text, WaitFrames };
enum class Button { Left, Right, Middle };

struct Mods {
  bool shift = false, ctrl = false, alt = false;
};

struct InputEvent {
  EventType type = EventType::Move;
  double x = 0, y = 0;       // window px (Press, Move, Release, DoubleClick, Scroll)
  Button button = Button::Left;  // Press, Release
  Mods mods;                 // Press, Scroll, Key (Move and Release: as at the press)
  double dy = 0;             // Scroll: wheel steps, > 0 away from the user
  // Key: "a".."z", "0".."9", "[", "]", "Space", "Delete", "Enter", "Escape",
  // "Backspace", "F1".
  std::string key;
  std::string text;          // Text: UTF-8 typed characters
  int frames = 0;            // WaitFrames: frames to draw before the next event
};

}  // namespace closeup::ui
