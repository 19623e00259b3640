// Program binaries kept on disk by a hash of everything that made them (the
// platform, the device and its driver version, the build options and the
// expanded source), so that a later process builds its programs from the
// binary: the driver's own cache (PoCL's) is still asked for the compiled
// kernels, but a program made from source costs a preprocessing of the
// whole source first (PoCL hashes the preprocessed text), and that is most
// of a warm start's build time.
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace closeup {

// Where the binaries go: $CLOSEUP_KERNEL_CACHE ("off": nowhere), else
// $POCL_CACHE_DIR/closeup-binaries (an empty PoCL cache then means an empty
// one here too: a cold start is cold), else $XDG_CACHE_HOME/closeup/kernels,
// else ~/.cache/closeup/kernels; "" when none of them is set.
std::string program_cache_dir();

class ProgramCache {
 public:
  explicit ProgramCache(std::string dir = program_cache_dir()) : dir_(std::move(dir)) {}
  bool enabled() const { return !dir_.empty(); }
  // The binary stored under `key` (any text), if there is one.
  std::optional<std::vector<unsigned char>> load(const std::string& key) const;
  // Stores it (a temporary file, then renamed: readers see whole files);
  // best effort: a cache that cannot be written is skipped, quietly.
  void store(const std::string& key, const std::vector<unsigned char>& binary) const;

 private:
  std::string path_of(const std::string& key) const;
  std::string dir_;
};

}  // namespace closeup
