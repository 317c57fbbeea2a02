#pragma once
// MCAP records (https://mcap.dev/spec), the subset GRASP writes and reads: every record of an
// uncompressed, chunked file with a summary section. Times are nanoseconds (MCAP's unit).
#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace grasp::mcap {

// "\x89MCAP0\r\n": at the start and at the end of every file.
inline constexpr std::array<std::uint8_t, 8> kMagic = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};

enum class Opcode : std::uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kAttachment = 0x09,
  kAttachmentIndex = 0x0A,
  kStatistics = 0x0B,
  kMetadata = 0x0C,
  kMetadataIndex = 0x0D,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

// Every record: opcode (1 byte) + content length (8 bytes, little-endian) + content.
inline constexpr std::size_t kRecordPrefixSize = 9;

struct Schema {
  std::uint16_t id = 0;  // > 0
  std::string name;      // e.g. "foxglove.CompressedImage"
  std::string encoding;  // e.g. "jsonschema"
  std::vector<std::uint8_t> data;
};

struct Channel {
  std::uint16_t id = 0;
  std::uint16_t schema_id = 0;
  std::string topic;
  std::string message_encoding;  // e.g. "json"
  std::map<std::string, std::string> metadata;
};

struct Message {
  std::uint16_t channel_id = 0;
  std::uint32_t sequence = 0;
  std::uint64_t log_time_ns = 0;      // when it was recorded (GRASP: received by the host)
  std::uint64_t publish_time_ns = 0;  // when it was made (GRASP: captured by the robot)
  std::vector<std::uint8_t> data;
};

struct ChunkIndex {
  std::uint64_t message_start_time_ns = 0;
  std::uint64_t message_end_time_ns = 0;
  std::uint64_t chunk_start_offset = 0;                          // file offset of the Chunk record's opcode
  std::uint64_t chunk_length = 0;                                // the whole Chunk record
  std::map<std::uint16_t, std::uint64_t> message_index_offsets;  // channel -> MessageIndex record offset
  std::uint64_t message_index_length = 0;                        // all MessageIndex records after the chunk
  std::string compression;                                       // "" (none)
  std::uint64_t compressed_size = 0;
  std::uint64_t uncompressed_size = 0;
};

struct Statistics {
  std::uint64_t message_count = 0;
  std::uint16_t schema_count = 0;
  std::uint32_t channel_count = 0;
  std::uint32_t attachment_count = 0;
  std::uint32_t metadata_count = 0;
  std::uint32_t chunk_count = 0;
  std::uint64_t message_start_time_ns = 0;
  std::uint64_t message_end_time_ns = 0;
  std::map<std::uint16_t, std::uint64_t> channel_message_counts;
};

}  // namespace grasp::mcap
