#include "ui/replay.h"

#include <cmath>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "host/core/error.h"

namespace closeup::ui {

namespace {

using json = nlohmann::json;

double number(const json& o, const char* key) {
  if (!o.contains(key)) throw Error(std::string("missing \"") + key + "\"");
  const json& v = o[key];
  if (!v.is_number() || !std::isfinite(v.get<double>()))
    throw Error(std::string("\"") + key + "\" must be a finite number");
  return v.get<double>();
}

std::string string(const json& o, const char* key) {
  if (!o.contains(key)) throw Error(std::string("missing \"") + key + "\"");
  if (!o[key].is_string()) throw Error(std::string("\"") + key + "\" must be a string");
  return o[key].get<std::string>();
}

Button button(const json& o) {
  const std::string b = string(o, "button");
  if (b == "left") return Button::Left;
  if (b == "right") return Button::Right;
  if (b == "middle") return Button::Middle;
  throw Error("unknown button '" + printable_snippet(b) + "' (expected left, right or middle)");
}

Mods mods(const json& o) {
  Mods m;
  if (!o.contains("mods")) return m;
  if (!o["mods"].is_array()) throw Error("\"mods\" must be an array of \"shift\", \"ctrl\", \"alt\"");
  for (const json& v : o["mods"]) {
    const std::string s = v.is_string() ? v.get<std::string>() : v.dump();
    if (s == "shift") m.shift = true;
    else if (s == "ctrl") m.ctrl = true;
    else if (s == "alt") m.alt = true;
    else throw Error("unknown modifier '" + printable_snippet(s) + "' (expected shift, ctrl or alt)");
  }
  return m;
}

InputEvent parse_event(const std::string& line) {
  json o;
  try {
    o = json::parse(line);
  } catch (const json::parse_error& e) {
    throw Error(std::string("not JSON: ") + e.what());
  }
  if (!o.is_object()) throw Error("each line must be one JSON object");
  const std::string type = string(o, "type");
  InputEvent e;
  auto point = [&] {
    e.x = number(o, "x");
    e.y = number(o, "y");
  };
  if (type == "press" || type == "release") {
    e.type = type == "press" ? EventType::Press : EventType::Release;
    e.button = button(o);
    point();
    e.mods = mods(o);
  } else if (type == "move") {
    e.type = EventType::Move;
    point();
  } else if (type == "double_click") {
    e.type = EventType::DoubleClick;
    point();
    e.mods = mods(o);
  } else if (type == "scroll") {
    e.type = EventType::Scroll;
    point();
    e.dy = number(o, "dy");
    e.mods = mods(o);
  } else if (type == "key") {
    e.type = EventType::Key;
    e.key = string(o, "key");
    if (e.key.empty()) throw Error("\"key\" must not be empty");
    e.mods = mods(o);
  } else if (type == "text") {
    e.type = EventType::Text;
    e.text = string(o, "text");
  } else if (type == "wait_frames") {
    e.type = EventType::WaitFrames;
    const double n = number(o, "n");
    if (n < 0 || n > 1e6 || n != std::floor(n)) throw Error("\"n\" must be a whole number in 0..1000000");
    e.frames = int(n);
  } else {
    throw Error("unknown event type '" + printable_snippet(type) +
                "' (expected press, move, release, double_click, scroll, key, text, wait_frames)");
  }
  return e;
}

}  // namespace

std::vector<InputEvent> parse_replay(const std::string& text, const std::string& source) {
  std::vector<InputEvent> events;
  std::istringstream in(text);
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    try {
      events.push_back(parse_event(line));
    } catch (const Error& e) {
      throw Error(source + ":" + std::to_string(n) + ": " + e.what());
    }
  }
  return events;
}

std::vector<InputEvent> load_replay(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw Error(path + ": cannot read replay file");
  std::ostringstream ss;
  ss << f.rdbuf();
  return parse_replay(ss.str(), path);
}

}  // namespace closeup::ui
