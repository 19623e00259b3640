// Closeup images cached by content: a closeup's pixels depend on its
// camera, size, style, display and volumes, never on where it sits on the
// screen (its centre snapped to whole pixels, docs/design.md "One frame"). So
// each closeup's last image is kept in its own rectangle of one device
// buffer, keyed by that content, and the composite places it wherever the
// closeup is now: a closeup that moves, or makes way, is not cast again.
//
// Memory is bounded by twice the frame's own closeup pixels; the least
// recently used images are evicted first.
#pragma once

#include <map>
#include <string>

#include "host/gpu/cl_runtime.h"

namespace closeup {

class CloseupAtlas {
 public:
  struct Slot {
    size_t offset = 0;  // first float4 of the image in the atlas buffer
    int width = 0, height = 0;
    long last_used = 0;
  };
  explicit CloseupAtlas(ClContext& cl) : cl_(cl) {}
  // Starts a frame whose closeups cover `frame_pixels` (their bounding
  // boxes): the capacity follows twice that.
  void begin_frame(size_t frame_pixels);
  // The image kept for `key`, marked used by this frame; nullptr if none.
  const Slot* find(const std::string& key);
  // A w x h rectangle for the image of `key`, for its closeup to be cast
  // into (kernels/closeups.cl closeup_images), evicting the least recently
  // used images not used by this frame to make room; nullptr (nothing
  // kept) when it does not fit.
  const Slot* reserve(const std::string& key, int w, int h);
  // Forgets every image (the next frame casts every closeup again).
  void clear() { slots_.clear(); }
  const ClMem& buffer() const { return buffer_; }
  size_t capacity() const { return capacity_; }  // float4s
  size_t used() const;                            // float4s held by images
  size_t images() const { return slots_.size(); }

 private:
  // Where an image of n float4s fits (first fit among the gaps), or npos.
  size_t find_gap(size_t n) const;
  void reallocate(size_t capacity);

  ClContext& cl_;
  ClMem buffer_;
  size_t capacity_ = 0;
  long frame_ = 0;
  std::map<std::string, Slot> slots_;
};

}  // namespace closeup
