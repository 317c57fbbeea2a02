#pragma once
// A sequential MCAP reader (https://mcap.dev/spec) for files of uncompressed chunks (what
// writer.hpp writes; other compressions are kUnsupported, naming it). It checks the magic, every
// chunk's CRC-32 and record lengths against max_record_size, and collects the Schemas and
// Channels as it meets them.
//
// A file that ends early (a recording cut by a full disk or a crash) is not an error: next()
// returns every message of its complete chunks, then the end, and truncated() tells.
#include <cstdint>
#include <deque>
#include <map>
#include <optional>
#include <span>

#include "grasp/mcap/records.hpp"
#include "grasp/mcap/sink.hpp"
#include "grasp/proto/result.hpp"

namespace grasp::mcap {

struct ReaderOptions {
  std::uint64_t max_record_size = std::uint64_t{256} << 20;  // larger: kTooLarge
};

class StreamReader {
 public:
  explicit StreamReader(Source& source, ReaderOptions options = {}) : src_(source), opt_(options) {}

  // The next message in file order; nullopt at the end of the data (the Footer, or a truncation).
  Result<std::optional<Message>> next();

  [[nodiscard]] const std::map<std::uint16_t, Schema>& schemas() const noexcept { return schemas_; }
  [[nodiscard]] const std::map<std::uint16_t, Channel>& channels() const noexcept { return channels_; }
  [[nodiscard]] const std::optional<Statistics>& statistics() const noexcept { return stats_; }
  [[nodiscard]] bool truncated() const noexcept { return truncated_; }
  [[nodiscard]] std::uint64_t chunks() const noexcept { return chunks_; }
  // The channel of `topic`, or nullptr.
  [[nodiscard]] const Channel* channel(std::string_view topic) const noexcept;

 private:
  Result<bool> read_record();  // false at the end
  Status on_record(Opcode op, std::span<const std::uint8_t> body, bool in_chunk);
  Status on_chunk(std::span<const std::uint8_t> body);
  Result<std::size_t> read_full(std::span<std::uint8_t> dst);

  Source& src_;
  ReaderOptions opt_;
  bool started_ = false;
  bool ended_ = false;
  bool truncated_ = false;
  std::uint64_t chunks_ = 0;
  std::uint64_t offset_ = 0;    // bytes read
  std::uint32_t data_crc_ = 0;  // CRC-32 of the data section read so far
  bool in_data_ = true;         // until DataEnd
  std::map<std::uint16_t, Schema> schemas_;
  std::map<std::uint16_t, Channel> channels_;
  std::optional<Statistics> stats_;
  std::deque<Message> pending_;
  std::vector<std::uint8_t> body_;
};

}  // namespace grasp::mcap
