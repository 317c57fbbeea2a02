// Writer: MCAP records in the order of the spec's "chunked, indexed" layout.
#include "grasp/mcap/writer.hpp"

#include <algorithm>
#include <utility>

#include "bytes.hpp"
#include "grasp/proto/frame.hpp"

namespace grasp::mcap {
using namespace detail;  // NOLINT(google-build-using-namespace): the byte primitives

namespace {

void put_schema(Bytes& out, const Schema& s) {
  const auto at = begin_record(out, Opcode::kSchema);
  put_u16(out, s.id);
  put_string(out, s.name);
  put_string(out, s.encoding);
  put_bytes32(out, s.data);
  end_record(out, at);
}

void put_channel(Bytes& out, const Channel& c) {
  const auto at = begin_record(out, Opcode::kChannel);
  put_u16(out, c.id);
  put_u16(out, c.schema_id);
  put_string(out, c.topic);
  put_string(out, c.message_encoding);
  const auto map_at = out.size();
  put_u32(out, 0);
  for (const auto& [k, v] : c.metadata) {
    put_string(out, k);
    put_string(out, v);
  }
  patch_le<std::uint32_t>(out, map_at, static_cast<std::uint32_t>(out.size() - map_at - 4));
  end_record(out, at);
}

void put_u16_u64_map(Bytes& out, const std::map<std::uint16_t, std::uint64_t>& m) {
  put_u32(out, static_cast<std::uint32_t>(m.size() * 10));
  for (const auto& [k, v] : m) {
    put_u16(out, k);
    put_u64(out, v);
  }
}

void put_statistics(Bytes& out, const Statistics& s) {
  const auto at = begin_record(out, Opcode::kStatistics);
  put_u64(out, s.message_count);
  put_u16(out, s.schema_count);
  put_u32(out, s.channel_count);
  put_u32(out, s.attachment_count);
  put_u32(out, s.metadata_count);
  put_u32(out, s.chunk_count);
  put_u64(out, s.message_start_time_ns);
  put_u64(out, s.message_end_time_ns);
  put_u16_u64_map(out, s.channel_message_counts);
  end_record(out, at);
}

void put_chunk_index(Bytes& out, const ChunkIndex& c) {
  const auto at = begin_record(out, Opcode::kChunkIndex);
  put_u64(out, c.message_start_time_ns);
  put_u64(out, c.message_end_time_ns);
  put_u64(out, c.chunk_start_offset);
  put_u64(out, c.chunk_length);
  put_u16_u64_map(out, c.message_index_offsets);
  put_u64(out, c.message_index_length);
  put_string(out, c.compression);
  put_u64(out, c.compressed_size);
  put_u64(out, c.uncompressed_size);
  end_record(out, at);
}

}  // namespace

Writer::Writer(std::unique_ptr<Sink> sink, WriterOptions options) : sink_(std::move(sink)), opt_(std::move(options)) {}

Writer::~Writer() = default;

Result<std::unique_ptr<Writer>> Writer::open(std::unique_ptr<Sink> sink, WriterOptions options) {
  if (!sink) return make_error(ErrorCode::kInvalidArgument, "mcap: no sink");
  if (options.chunk_size < 1024) return make_error(ErrorCode::kInvalidArgument, "mcap: chunk_size must be >= 1024");
  std::unique_ptr<Writer> w(new Writer(std::move(sink), std::move(options)));
  Bytes out(kMagic.begin(), kMagic.end());
  const auto at = begin_record(out, Opcode::kHeader);
  put_string(out, w->opt_.profile);
  put_string(out, w->opt_.library);
  end_record(out, at);
  if (auto s = w->emit(out); !s) return s.error();
  w->chunk_.reserve(w->opt_.chunk_size + 4096);
  return w;
}

Status Writer::fail(const Error& e) {
  if (status_) status_ = e;
  return status_;
}

// The one path to the sink: counts the offset and the data section's CRC (until DataEnd).
Status Writer::emit(std::span<const std::uint8_t> bytes) {
  if (!status_) return status_;
  if (auto s = sink_->write(bytes); !s) {
    return fail(
        make_error(s.error().code, "mcap: write failed at byte " + std::to_string(offset_) + ": " + s.error().message));
  }
  if (!closed_) data_crc_ = proto::crc32(bytes, data_crc_);
  offset_ += bytes.size();
  return {};
}

Result<std::uint16_t> Writer::add_schema(std::string name, std::string encoding, std::span<const std::uint8_t> data) {
  if (closed_) return make_error(ErrorCode::kUnsupported, "mcap: writer is closed");
  if (!status_) return status_.error();
  if (schemas_.size() >= 0xFFFE) return make_error(ErrorCode::kTooLarge, "mcap: too many schemas");
  Schema s{static_cast<std::uint16_t>(schemas_.size() + 1), std::move(name), std::move(encoding),
           std::vector<std::uint8_t>(data.begin(), data.end())};
  Bytes out;
  put_schema(out, s);
  if (auto st = emit(out); !st) return st.error();
  schemas_.push_back(std::move(s));
  stats_.schema_count = static_cast<std::uint16_t>(schemas_.size());
  return schemas_.back().id;
}

Result<std::uint16_t> Writer::add_channel(std::uint16_t schema_id, std::string topic, std::string message_encoding,
                                          std::map<std::string, std::string> metadata) {
  if (closed_) return make_error(ErrorCode::kUnsupported, "mcap: writer is closed");
  if (!status_) return status_.error();
  if (schema_id > schemas_.size()) {
    return make_error(ErrorCode::kInvalidArgument,
                      "mcap: channel '" + topic + "': no schema " + std::to_string(schema_id));
  }
  if (channels_.size() >= 0xFFFE) return make_error(ErrorCode::kTooLarge, "mcap: too many channels");
  Channel c{static_cast<std::uint16_t>(channels_.size() + 1), schema_id, std::move(topic), std::move(message_encoding),
            std::move(metadata)};
  Bytes out;
  put_channel(out, c);
  if (auto st = emit(out); !st) return st.error();
  channels_.push_back(std::move(c));
  stats_.channel_count = static_cast<std::uint32_t>(channels_.size());
  return channels_.back().id;
}

Status Writer::write(std::uint16_t channel_id, std::uint64_t log_time_ns, std::uint64_t publish_time_ns,
                     std::span<const std::uint8_t> data) {
  if (closed_) return make_error(ErrorCode::kUnsupported, "mcap: writer is closed");
  if (!status_) return status_;
  if (channel_id == 0 || channel_id > channels_.size()) {
    return make_error(ErrorCode::kInvalidArgument, "mcap: no channel " + std::to_string(channel_id));
  }
  if (chunk_.empty()) {
    chunk_start_ns_ = chunk_end_ns_ = log_time_ns;
  } else {
    chunk_start_ns_ = std::min(chunk_start_ns_, log_time_ns);
    chunk_end_ns_ = std::max(chunk_end_ns_, log_time_ns);
  }
  chunk_entries_[channel_id].emplace_back(log_time_ns, chunk_.size());
  std::uint32_t& seq = next_sequence_[channel_id];
  const auto at = begin_record(chunk_, Opcode::kMessage);
  put_u16(chunk_, channel_id);
  put_u32(chunk_, seq++);
  put_u64(chunk_, log_time_ns);
  put_u64(chunk_, publish_time_ns);
  put_raw(chunk_, data);
  end_record(chunk_, at);

  if (stats_.message_count == 0) {
    stats_.message_start_time_ns = stats_.message_end_time_ns = log_time_ns;
  } else {
    stats_.message_start_time_ns = std::min(stats_.message_start_time_ns, log_time_ns);
    stats_.message_end_time_ns = std::max(stats_.message_end_time_ns, log_time_ns);
  }
  ++stats_.message_count;
  ++stats_.channel_message_counts[channel_id];
  if (chunk_.size() >= opt_.chunk_size) return flush_chunk();
  return {};
}

// The open chunk as a Chunk record, then one MessageIndex per channel in it.
Status Writer::flush_chunk() {
  if (chunk_.empty()) return status_;
  ChunkIndex ci;
  ci.message_start_time_ns = chunk_start_ns_;
  ci.message_end_time_ns = chunk_end_ns_;
  ci.chunk_start_offset = offset_;
  ci.compressed_size = ci.uncompressed_size = chunk_.size();
  Bytes head;
  put_u8(head, static_cast<std::uint8_t>(Opcode::kChunk));
  put_u64(head, 8 + 8 + 8 + 4 + 4 + 8 + chunk_.size());
  put_u64(head, chunk_start_ns_);
  put_u64(head, chunk_end_ns_);
  put_u64(head, chunk_.size());
  put_u32(head, proto::crc32(chunk_));
  put_string(head, "");
  put_u64(head, chunk_.size());
  ci.chunk_length = head.size() + chunk_.size();
  if (auto s = emit(head); !s) return s;
  if (auto s = emit(chunk_); !s) return s;

  Bytes idx;
  for (const auto& [channel, entries] : chunk_entries_) {
    ci.message_index_offsets[channel] = offset_ + idx.size();
    const auto at = begin_record(idx, Opcode::kMessageIndex);
    put_u16(idx, channel);
    put_u32(idx, static_cast<std::uint32_t>(entries.size() * 16));
    for (const auto& [t, off] : entries) {
      put_u64(idx, t);
      put_u64(idx, off);
    }
    end_record(idx, at);
  }
  ci.message_index_length = idx.size();
  if (auto s = emit(idx); !s) return s;
  chunk_indexes_.push_back(std::move(ci));
  ++stats_.chunk_count;
  chunk_.clear();
  chunk_entries_.clear();
  return {};
}

// The summary section from `summary_start` on; `offsets_start` gets where its SummaryOffsets begin.
std::vector<std::uint8_t> Writer::summary(std::uint64_t summary_start, std::uint64_t& offsets_start) const {
  Bytes s;
  struct Group {
    Opcode op;
    std::uint64_t start;
    std::uint64_t length;
  };
  std::vector<Group> groups;
  auto group = [&](Opcode op, auto&& body) {
    const std::size_t from = s.size();
    body();
    if (s.size() > from) groups.push_back({op, summary_start + from, s.size() - from});
  };
  group(Opcode::kSchema, [&] {
    for (const auto& x : schemas_) put_schema(s, x);
  });
  group(Opcode::kChannel, [&] {
    for (const auto& x : channels_) put_channel(s, x);
  });
  group(Opcode::kStatistics, [&] { put_statistics(s, stats_); });
  group(Opcode::kChunkIndex, [&] {
    for (const auto& x : chunk_indexes_) put_chunk_index(s, x);
  });
  offsets_start = summary_start + s.size();
  for (const auto& g : groups) {
    const auto at = begin_record(s, Opcode::kSummaryOffset);
    put_u8(s, static_cast<std::uint8_t>(g.op));
    put_u64(s, g.start);
    put_u64(s, g.length);
    end_record(s, at);
  }
  return s;
}

Status Writer::close() {
  if (closed_) return status_;
  if (auto s = flush_chunk(); !s) {
    closed_ = true;
    return s;
  }
  closed_ = true;  // from here on emit() no longer adds to the data section's CRC
  Bytes data_end;
  const auto at = begin_record(data_end, Opcode::kDataEnd);
  put_u32(data_end, data_crc_);
  end_record(data_end, at);
  if (auto s = emit(data_end); !s) return s;

  const std::uint64_t summary_start = offset_;
  std::uint64_t offsets_start = 0;
  Bytes tail = summary(summary_start, offsets_start);
  put_u8(tail, static_cast<std::uint8_t>(Opcode::kFooter));
  put_u64(tail, 20);
  put_u64(tail, summary_start);
  put_u64(tail, offsets_start);
  put_u32(tail, proto::crc32(tail));  // the summary CRC covers everything from summary_start to here
  put_raw(tail, kMagic);
  if (auto s = emit(tail); !s) return s;
  if (auto s = sink_->flush(); !s) return fail(make_error(s.error().code, "mcap: " + s.error().message));
  return {};
}

}  // namespace grasp::mcap
