#include "ui/undo_stack.h"

#include <utility>

namespace closeup::ui {

void UndoStack::push(const Scene& before) {
  undo_.push_back(before);
  if (undo_.size() > max_depth_) undo_.erase(undo_.begin());
  redo_.clear();
}

bool UndoStack::undo(Scene& current) {
  if (undo_.empty()) return false;
  redo_.push_back(std::move(current));
  current = std::move(undo_.back());
  undo_.pop_back();
  return true;
}

bool UndoStack::redo(Scene& current) {
  if (redo_.empty()) return false;
  undo_.push_back(std::move(current));
  current = std::move(redo_.back());
  redo_.pop_back();
  return true;
}

bool UndoStack::revert(Scene& current) {
  if (undo_.empty()) return false;
  current = std::move(undo_.back());
  undo_.pop_back();
  return true;
}

void UndoStack::clear() {
  undo_.clear();
  redo_.clear();
}

}  // namespace closeup::ui
