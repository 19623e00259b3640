#include "layout/layout_session.h"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "layout/layout_internal.h"

namespace closeup::layout {

namespace {
const glm::dvec2 kNoSweep(std::numeric_limits<double>::quiet_NaN());
}

LayoutSession::LayoutSession(int width_px, int height_px, Params params)
    : width_(0), height_(0), params_(params) {
  set_image_size(width_px, height_px);
}

void LayoutSession::set_image_size(int width_px, int height_px) {
  if (width_px <= 0 || height_px <= 0)
    throw std::invalid_argument("layout: session: image size must be positive, got " +
                                std::to_string(width_px) + "x" + std::to_string(height_px));
  width_ = width_px;
  height_ = height_px;
}

void LayoutSession::set_overview_hull(std::vector<glm::dvec2> hull_px) { hull_ = std::move(hull_px); }
void LayoutSession::set_params(const Params& params) { params_ = params; }

int LayoutSession::index_of(Handle h) const {
  for (std::size_t i = 0; i < items_.size(); ++i)
    if (items_[i].id == h) return int(i);
  return -1;
}

int LayoutSession::checked(Handle h) const {
  const int i = index_of(h);
  if (i < 0) throw std::invalid_argument("layout: session: unknown closeup handle " + std::to_string(h));
  return i;
}

LayoutSession::Handle LayoutSession::add(Item item) {
  item.id = next_++;
  items_.push_back(item);
  sweep_from_.push_back(kNoSweep);
  return item.id;
}

void LayoutSession::remove(Handle h) {
  const int i = checked(h);
  items_.erase(items_.begin() + i);
  sweep_from_.erase(sweep_from_.begin() + i);
}

void LayoutSession::move(Handle h, glm::dvec2 center_px) {
  const int i = checked(h);
  if (!std::isfinite(center_px.x) || !std::isfinite(center_px.y))
    throw std::invalid_argument("layout: session: move: centre is not finite");
  Item& it = items_[i];
  // Several moves between relayouts travel from where the body last was.
  if (std::isnan(sweep_from_[i].x) && it.has_position) sweep_from_[i] = it.center_px;
  it.center_px = center_px;
  it.pinned = true;
  it.has_position = true;
}

void LayoutSession::resize(Handle h, double scale) {
  const int i = checked(h);
  if (!(std::isfinite(scale) && scale > 0.0))
    throw std::invalid_argument("layout: session: resize: scale must be finite and > 0");
  Item& it = items_[i];
  // Start from the size on screen (after any crowding shrink), so the
  // closeup grows or shrinks from what the user sees.
  Item now = sized(it, width_, height_, params_);
  for (const Item& r : result_.items)
    if (r.id == h) now = r;
  it.radius_px = now.radius_px * scale;
  it.size_px = now.size_px * scale;
  it.fixed_size = true;
  it.squeeze = 1.0;
}

void LayoutSession::set_importance(Handle h, double importance) {
  Item& it = items_[checked(h)];
  it.importance = importance;  // validated by the layout
  it.fixed_size = false;
  it.squeeze = 1.0;
}

void LayoutSession::set_anchor(Handle h, glm::dvec2 anchor_px) { items_[checked(h)].anchor_px = anchor_px; }

void LayoutSession::pin(Handle h, bool pinned) {
  Item& it = items_[checked(h)];
  it.pinned = pinned;
  if (pinned) it.has_position = true;
}

const Result& LayoutSession::relayout() {
  Input in;
  in.width = width_;
  in.height = height_;
  in.overview_hull = hull_;
  in.items = items_;
  in.params = params_;
  result_ = detail::run_layout(in, sweep_from_);
  for (std::size_t i = 0; i < items_.size(); ++i) {
    items_[i].center_px = result_.items[i].center_px;
    items_[i].has_position = true;
    items_[i].squeeze = result_.items[i].squeeze;
    sweep_from_[i] = kNoSweep;
  }
  return result_;
}

const Item& LayoutSession::item(Handle h) const { return items_[checked(h)]; }

std::vector<LayoutSession::Handle> LayoutSession::handles() const {
  std::vector<Handle> out;
  for (const Item& it : items_) out.push_back(it.id);
  return out;
}

}  // namespace closeup::layout
