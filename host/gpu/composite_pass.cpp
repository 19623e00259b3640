#include "host/gpu/composite_pass.h"

#include <algorithm>

#include "host/core/error.h"

namespace closeup {

void CompositeRegion::add(int ax0, int ay0, int ax1, int ay1) {
  if (ax0 >= ax1 || ay0 >= ay1) return;
  // Merged with every rectangle it overlaps or nearly touches (within a
  // work-group: apart, the two would be rounded into the same groups
  // anyway), so the rectangles stay disjoint and few; past kMaxRects, one
  // bounding box (a dispatch per rectangle costs too).
  constexpr int kNear = CU_TILE;
  constexpr size_t kMaxRects = 16;
  Rect r{ax0, ay0, ax1, ay1};
  for (bool merged = true; merged;) {
    merged = false;
    for (size_t i = 0; i < rects.size(); ++i) {
      const Rect& o = rects[i];
      if (o.x0 <= r.x1 + kNear && r.x0 <= o.x1 + kNear && o.y0 <= r.y1 + kNear && r.y0 <= o.y1 + kNear) {
        r = Rect{std::min(r.x0, o.x0), std::min(r.y0, o.y0), std::max(r.x1, o.x1), std::max(r.y1, o.y1)};
        rects.erase(rects.begin() + std::ptrdiff_t(i));
        merged = true;
        break;
      }
    }
  }
  rects.push_back(r);
  if (rects.size() > kMaxRects) {
    Rect b = rects[0];
    for (const Rect& o : rects)
      b = Rect{std::min(b.x0, o.x0), std::min(b.y0, o.y0), std::max(b.x1, o.x1), std::max(b.y1, o.y1)};
    rects = {b};
  }
}

CompositePass::CompositePass(ClContext& cl)
    : cl_(cl), kernel_(cl.kernel("composite.cl", "", "composite")) {
  comp_ = cl.buffer(CL_MEM_READ_ONLY, sizeof(CuComposite));
}

std::string CompositePass::key(const CuComposite& comp, const std::vector<int>& layer_generations) {
  std::string k(reinterpret_cast<const char*>(&comp), sizeof comp);  // zero-filled before it is set
  k.append(reinterpret_cast<const char*>(layer_generations.data()), layer_generations.size() * sizeof(int));
  return k;
}

void CompositePass::set_decoration_tiles(const std::vector<int>& first, const std::vector<int>& list) {
  tile_first_.write(cl_, first.data(), first.size() * sizeof(int));
  tile_decos_.write(cl_, list.data(), list.size() * sizeof(int));
}

std::vector<CompositeRegion::Rect> CompositePass::groups(const CompositeRegion& dirty, int W, int H) const {
  std::vector<CompositeRegion::Rect> rects;
  for (const CompositeRegion::Rect& r : dirty.rects) {
    const CompositeRegion::Rect c{std::max(0, r.x0) / CU_TILE * CU_TILE, std::max(0, r.y0) / CU_TILE * CU_TILE,
                                  std::min(W, r.x1), std::min(H, r.y1)};
    if (c.x1 > c.x0 && c.y1 > c.y0) rects.push_back(c);
  }
  return rects;
}

size_t CompositePass::run(const std::string& key, const CuComposite& comp, const CompositeLayers& in,
                          CompositeRegion& dirty) {
  const int W = comp.width, H = comp.height;
  cl_.write(comp_, sizeof comp, &comp);
  if (shared_ && (W != width_ || H != height_))
    throw Error("the shared output image is " + std::to_string(width_) + "x" + std::to_string(height_) +
                ", the frame " + std::to_string(W) + "x" + std::to_string(H));
  if (W != width_ || H != height_) {
    out_ = cl_.image_rgba8(W, H);
    width_ = W;
    height_ = H;
    dirty.add_all(W, H);
  }
  if (key_.empty() || (!shared_ && rgba_.size() != size_t(W) * H * 4)) dirty.add_all(W, H);
  const std::vector<CompositeRegion::Rect> rects = groups(dirty, W, H);
  dirty = CompositeRegion{};
  key_ = key;
  set_args(kernel_.get(), comp_, *in.decorations, tile_first_.mem(), tile_decos_.mem(), *in.overview_rgba,
           *in.overview_values, *in.ids, *in.closeups, *in.text, *in.placement, *in.atlas, *in.value_colours,
           out_);
  size_t pixels = 0;
  if (rects.empty()) return pixels;
  if (shared_) cl_.acquire_gl(out_);  // the GL texture itself: nothing crosses the bus
  for (const CompositeRegion::Rect& r : rects) {
    const size_t offset[2] = {size_t(r.x0), size_t(r.y0)};
    const size_t global[2] = {size_t(r.x1 - r.x0 + CU_TILE - 1) / CU_TILE * CU_TILE,
                              size_t(r.y1 - r.y0 + CU_TILE - 1) / CU_TILE * CU_TILE};
    const size_t local[2] = {CU_TILE, CU_TILE};
    cl_.enqueue(kernel_.get(), 2, offset, global, local);
    pixels += size_t(r.x1 - r.x0) * size_t(r.y1 - r.y0);
  }
  if (shared_) cl_.release_gl(out_);
  cl_.finish();
  if (shared_) {
    rgba_.clear();
  } else {
    rgba_.resize(size_t(W) * H * 4);
    for (const CompositeRegion::Rect& r : rects) cl_.read_image_rect(out_, r.x0, r.y0, r.x1 - r.x0, r.y1 - r.y0, W, rgba_.data());
  }
  return pixels;
}

void CompositePass::share_output(ClMem image, int width, int height) {
  out_ = std::move(image);
  width_ = width;
  height_ = height;
  shared_ = true;
  key_.clear();
}

void CompositePass::warm_up_offset() {
  const size_t offset[2] = {CU_TILE, CU_TILE}, tile[2] = {CU_TILE, CU_TILE};
  cl_.enqueue(kernel_.get(), 2, offset, tile, tile);
  cl_.finish();
}

}  // namespace closeup
