// StreamReader: records in file order, chunks opened in place, the data section's CRC checked at
// DataEnd and each chunk's at the chunk.
#include "grasp/mcap/reader.hpp"

#include <algorithm>
#include <string>

#include "bytes.hpp"
#include "grasp/proto/frame.hpp"

namespace grasp::mcap {
using detail::Cursor;

namespace {

Error malformed(Opcode op, std::uint64_t at) {
  return make_error(ErrorCode::kTruncated, "mcap: malformed record (opcode 0x" + std::to_string(static_cast<int>(op)) +
                                               ") at byte " + std::to_string(at));
}

std::map<std::uint16_t, std::uint64_t> u16_u64_map(Cursor& c) {
  std::map<std::uint16_t, std::uint64_t> m;
  Cursor in(c.raw(c.u32()));
  while (c.ok() && in.ok() && in.left() > 0) {
    const auto k = in.u16();
    m[k] = in.u64();
  }
  return m;
}

}  // namespace

Result<std::size_t> MemorySource::read(std::span<std::uint8_t> dst) {
  const std::size_t n = std::min(dst.size(), bytes_.size() - pos_);
  std::copy_n(bytes_.begin() + static_cast<std::ptrdiff_t>(pos_), n, dst.begin());
  pos_ += n;
  return n;
}

const Channel* StreamReader::channel(std::string_view topic) const noexcept {
  for (const auto& [id, c] : channels_) {
    if (c.topic == topic) return &c;
  }
  return nullptr;
}

Result<std::size_t> StreamReader::read_full(std::span<std::uint8_t> dst) {
  std::size_t got = 0;
  while (got < dst.size()) {
    auto n = src_.read(dst.subspan(got));
    if (!n) return n.error();
    if (*n == 0) break;
    got += *n;
  }
  offset_ += got;
  return got;
}

Result<bool> StreamReader::read_record() {
  if (!started_) {
    std::array<std::uint8_t, kMagic.size()> magic{};
    auto n = read_full(magic);
    if (!n) return n.error();
    if (*n != magic.size() || magic != kMagic) return make_error(ErrorCode::kBadMagic, "mcap: not an MCAP file");
    data_crc_ = proto::crc32(magic, data_crc_);
    started_ = true;
  }
  std::array<std::uint8_t, kRecordPrefixSize> prefix{};
  const std::uint64_t at = offset_;
  auto n = read_full(prefix);
  if (!n) return n.error();
  if (*n < prefix.size()) {
    truncated_ = true;  // no Footer: the file ends here
    return false;
  }
  Cursor c(prefix);
  const auto op = static_cast<Opcode>(c.u8());
  const std::uint64_t len = c.u64();
  if (len > opt_.max_record_size) {
    return make_error(ErrorCode::kTooLarge, "mcap: record of " + std::to_string(len) + " bytes at byte " +
                                                std::to_string(at) + " (limit " + std::to_string(opt_.max_record_size) +
                                                ")");
  }
  if (op == Opcode::kDataEnd) in_data_ = false;  // DataEnd itself is not in the data section's CRC
  if (in_data_) data_crc_ = proto::crc32(prefix, data_crc_);
  body_.resize(static_cast<std::size_t>(len));
  n = read_full(body_);
  if (!n) return n.error();
  if (*n < body_.size()) {
    truncated_ = true;
    return false;
  }
  if (in_data_) data_crc_ = proto::crc32(body_, data_crc_);
  if (auto s = on_record(op, body_, false); !s) return s.error();
  return true;
}

Status StreamReader::on_record(Opcode op, std::span<const std::uint8_t> body, bool in_chunk) {
  Cursor c(body);
  switch (op) {
    case Opcode::kSchema: {
      Schema s;
      s.id = c.u16();
      s.name = c.string();
      s.encoding = c.string();
      s.data = c.bytes32();
      if (c.ok()) schemas_[s.id] = std::move(s);
      break;
    }
    case Opcode::kChannel: {
      Channel ch;
      ch.id = c.u16();
      ch.schema_id = c.u16();
      ch.topic = c.string();
      ch.message_encoding = c.string();
      Cursor m(c.raw(c.u32()));
      while (c.ok() && m.ok() && m.left() > 0) {
        auto k = m.string();
        ch.metadata[k] = m.string();
      }
      if (c.ok() && m.ok()) channels_[ch.id] = std::move(ch);
      break;
    }
    case Opcode::kMessage: {
      Message msg;
      msg.channel_id = c.u16();
      msg.sequence = c.u32();
      msg.log_time_ns = c.u64();
      msg.publish_time_ns = c.u64();
      auto data = c.rest();
      msg.data.assign(data.begin(), data.end());
      if (c.ok()) pending_.push_back(std::move(msg));
      break;
    }
    case Opcode::kChunk:
      if (in_chunk) return make_error(ErrorCode::kInvalidArgument, "mcap: a chunk inside a chunk");
      return on_chunk(body);
    case Opcode::kStatistics: {
      Statistics s;
      s.message_count = c.u64();
      s.schema_count = c.u16();
      s.channel_count = c.u32();
      s.attachment_count = c.u32();
      s.metadata_count = c.u32();
      s.chunk_count = c.u32();
      s.message_start_time_ns = c.u64();
      s.message_end_time_ns = c.u64();
      s.channel_message_counts = u16_u64_map(c);
      if (c.ok()) stats_ = std::move(s);
      break;
    }
    case Opcode::kDataEnd: {
      const std::uint32_t crc = c.u32();
      if (c.ok() && crc != 0 && crc != data_crc_) {
        return make_error(ErrorCode::kBadCrc, "mcap: data section CRC mismatch");
      }
      break;
    }
    case Opcode::kFooter:
      ended_ = true;
      break;
    default:
      break;  // Header, indexes, attachments, metadata: not needed to read the messages
  }
  if (!c.ok()) return malformed(op, offset_);
  return {};
}

Status StreamReader::on_chunk(std::span<const std::uint8_t> body) {
  Cursor c(body);
  c.u64();  // message_start_time
  c.u64();  // message_end_time
  const std::uint64_t uncompressed_size = c.u64();
  const std::uint32_t crc = c.u32();
  const std::string compression = c.string();
  auto records = c.raw(c.u64());
  if (!c.ok()) return malformed(Opcode::kChunk, offset_);
  if (!compression.empty()) {
    return make_error(ErrorCode::kUnsupported, "mcap: chunk compression \"" + compression + "\" is not supported");
  }
  if (records.size() != uncompressed_size) return malformed(Opcode::kChunk, offset_);
  if (crc != 0 && proto::crc32(records) != crc) {
    return make_error(ErrorCode::kBadCrc, "mcap: chunk " + std::to_string(chunks_) + " ending at byte " +
                                              std::to_string(offset_) + ": CRC mismatch");
  }
  ++chunks_;
  Cursor in(records);
  while (in.ok() && in.left() > 0) {
    const auto op = static_cast<Opcode>(in.u8());
    auto rec = in.raw(in.u64());
    if (!in.ok()) return malformed(Opcode::kChunk, offset_);
    if (auto s = on_record(op, rec, true); !s) return s;
  }
  return {};
}

Result<std::optional<Message>> StreamReader::next() {
  for (;;) {
    if (!pending_.empty()) {
      Message m = std::move(pending_.front());
      pending_.pop_front();
      return std::optional<Message>(std::move(m));
    }
    if (ended_) return std::optional<Message>();
    auto more = read_record();
    if (!more) return more.error();
    if (!*more) {
      ended_ = true;
      return std::optional<Message>();
    }
  }
}

}  // namespace grasp::mcap
