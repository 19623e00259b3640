// A main() for the fuzz targets without libFuzzer: runs LLVMFuzzerTestOneInput
// once on every file named (folders: every file inside, sorted), so the
// targets build with the ordinary compiler and run under valgrind, which sees
// reads and writes inside the uninstrumented libraries (GDCM and its codecs,
// teem, niftilib, zlib) that AddressSanitizer cannot. With --quiet prints
// nothing; otherwise one line "replayed N inputs" on stdout. --time runs each
// input 20 times and prints its median time in microseconds (to find the
// inputs that slow a fuzzer down).
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerInitialize(int* argc, char*** argv);
extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size);

int main(int argc, char** argv) {
  LLVMFuzzerInitialize(&argc, &argv);
  namespace fs = std::filesystem;
  bool quiet = false, timed = false;
  std::vector<std::string> files;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--quiet") == 0 || std::strcmp(argv[i], "--time") == 0) {
      (argv[i][2] == 'q' ? quiet : timed) = true;
      continue;
    }
    std::error_code ec;
    if (fs::is_directory(argv[i], ec)) {
      std::vector<std::string> in;
      for (const fs::directory_entry& e : fs::directory_iterator(argv[i], ec))
        if (e.is_regular_file()) in.push_back(e.path().string());
      std::sort(in.begin(), in.end());
      files.insert(files.end(), in.begin(), in.end());
    } else if (fs::is_regular_file(argv[i], ec)) {
      files.push_back(argv[i]);
    } else {
      std::fprintf(stderr, "%s: no such file or folder\n", argv[i]);
      return 2;
    }
  }
  for (const std::string& f : files) {
    std::ifstream in(f, std::ios::binary);
    const std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (!in.eof() && in.fail()) {
      std::fprintf(stderr, "%s: cannot read\n", f.c_str());
      return 2;
    }
    // A copy of exactly the input's size, as libFuzzer hands it over, so
    // valgrind reports a read one past the end.
    std::vector<uint8_t> data(bytes.begin(), bytes.end());
    if (!timed) {
      LLVMFuzzerTestOneInput(data.data(), data.size());
      continue;
    }
    std::vector<double> us;
    for (int r = 0; r < 20; ++r) {
      const auto t0 = std::chrono::steady_clock::now();
      LLVMFuzzerTestOneInput(data.data(), data.size());
      us.push_back(std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count());
    }
    std::nth_element(us.begin(), us.begin() + 10, us.end());
    std::printf("%10.1f us  %s\n", us[10], f.c_str());
  }
  if (!quiet) std::printf("replayed %zu inputs\n", files.size());
  return 0;
}
