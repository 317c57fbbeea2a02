// Writes the seed corpora: gen_fuzz_corpus <dir> creates <dir>/decoder/* and <dir>/messages/*.
// Run it after a protocol change and commit tests/fuzz/corpus/:
//   build/h-fuzz/bin/gen_fuzz_corpus tests/fuzz/corpus
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "proto_harness.hpp"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s CORPUS_DIR\n", argv[0]);
    return 2;
  }
  namespace fs = std::filesystem;
  const fs::path root(argv[1]);
  auto write = [&](const char* sub, const grasp::proto::fuzz::Seeds& seeds) {
    fs::create_directories(root / sub);
    for (const auto& [name, data] : seeds) {
      std::ofstream f(root / sub / name, std::ios::binary);
      f.write(reinterpret_cast<const char*>(data.data()), static_cast<std::streamsize>(data.size()));
      std::printf("%s/%s (%zu bytes)\n", sub, name.c_str(), data.size());
    }
  };
  write("decoder", grasp::proto::fuzz::decoder_seeds());
  write("messages", grasp::proto::fuzz::messages_seeds());
  return 0;
}
