// Undo and redo of every scene edit as whole-scene snapshots: a scene is a
// few kilobytes of plain data, so a snapshot per edit is cheap and restores
// the scene exactly (no inverse operations to get wrong).
#pragma once

#include <cstddef>
#include <vector>

#include "host/scene/scene.h"

namespace closeup::ui {

class UndoStack {
 public:
  explicit UndoStack(size_t max_depth = 256) : max_depth_(max_depth) {}
  // Records the scene as it was before an edit; forgets what could be redone.
  void push(const Scene& before);
  // Swaps `current` with the scene before the last edit (or after the last
  // undone one). False, and `current` untouched, when there is none.
  bool undo(Scene& current);
  bool redo(Scene& current);
  // Back to the scene before the last edit, which is forgotten (an edit the
  // renderer refused): nothing to redo. False when there is none.
  bool revert(Scene& current);
  void clear();
  size_t undo_depth() const { return undo_.size(); }
  size_t redo_depth() const { return redo_.size(); }

 private:
  size_t max_depth_;
  std::vector<Scene> undo_, redo_;
};

}  // namespace closeup::ui
