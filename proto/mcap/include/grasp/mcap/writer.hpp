#pragma once
// An MCAP writer (https://mcap.dev/spec): magic, Header, Schema and Channel records, Messages in
// uncompressed Chunks (each with its CRC-32 and MessageIndex records), DataEnd with the data
// section's CRC-32, and a summary section (Schemas, Channels, Statistics, ChunkIndexes, one
// SummaryOffset per group) ending in a Footer with the summary CRC and the closing magic.
//
// Pure encoding over a Sink; no I/O of its own (file.hpp has the file sink). Memory is bounded:
// one open chunk of at most about chunk_size bytes (a larger message gets a chunk of its own) and
// one ChunkIndex (~100 bytes) per closed chunk for the summary.
//
// Errors: the first Sink error is kept and returned by every later call (status()), and nothing
// more is written: a full disk ends the recording, with the error naming the file position.
// Readers then still get every chunk written before it (reader.hpp reads truncated files).
// Not thread-safe: one owner.
#include <cstdint>
#include <map>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "grasp/mcap/records.hpp"
#include "grasp/mcap/sink.hpp"
#include "grasp/proto/result.hpp"

namespace grasp::mcap {

struct WriterOptions {
  std::string profile;                            // Header.profile ("" : none)
  std::string library = "grasp";                  // Header.library
  std::size_t chunk_size = std::size_t{1} << 20;  // a chunk is closed once it holds this many bytes
};

class Writer {
 public:
  // Writes the magic and the Header; the error is the sink's.
  static Result<std::unique_ptr<Writer>> open(std::unique_ptr<Sink> sink, WriterOptions options = {});
  ~Writer();
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  // Ids count from 1. A Schema/Channel record is written to the data section at once (before any
  // message that uses it, as stream readers need) and again in the summary.
  Result<std::uint16_t> add_schema(std::string name, std::string encoding, std::span<const std::uint8_t> data);
  Result<std::uint16_t> add_channel(std::uint16_t schema_id, std::string topic, std::string message_encoding,
                                    std::map<std::string, std::string> metadata = {});
  // The channel's sequence numbers count from 0.
  Status write(std::uint16_t channel_id, std::uint64_t log_time_ns, std::uint64_t publish_time_ns,
               std::span<const std::uint8_t> data);
  // Closes the open chunk, writes DataEnd, the summary, the Footer and the magic, and flushes.
  // Idempotent; after close() every write fails.
  Status close();

  [[nodiscard]] const Status& status() const noexcept { return status_; }
  [[nodiscard]] std::uint64_t bytes_written() const noexcept { return offset_; }
  [[nodiscard]] const Statistics& statistics() const noexcept { return stats_; }
  [[nodiscard]] bool closed() const noexcept { return closed_; }

 private:
  Writer(std::unique_ptr<Sink> sink, WriterOptions options);
  Status emit(std::span<const std::uint8_t> bytes);
  Status flush_chunk();
  Status fail(const Error& e);
  std::vector<std::uint8_t> summary(std::uint64_t summary_start, std::uint64_t& offsets_start) const;

  std::unique_ptr<Sink> sink_;
  WriterOptions opt_;
  Status status_;
  bool closed_ = false;
  std::uint64_t offset_ = 0;    // bytes accepted by the sink
  std::uint32_t data_crc_ = 0;  // CRC-32 of the data section so far
  std::vector<Schema> schemas_;
  std::vector<Channel> channels_;
  std::map<std::uint16_t, std::uint32_t> next_sequence_;
  Statistics stats_;
  std::vector<ChunkIndex> chunk_indexes_;
  // The open chunk: its records, time span and per-channel (log_time, offset) entries.
  std::vector<std::uint8_t> chunk_;
  std::uint64_t chunk_start_ns_ = 0;
  std::uint64_t chunk_end_ns_ = 0;
  std::map<std::uint16_t, std::vector<std::pair<std::uint64_t, std::uint64_t>>> chunk_entries_;
};

}  // namespace grasp::mcap
