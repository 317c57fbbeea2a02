// grasp::mcap writer and reader: round trip, the file layout of the spec, bounded chunks, CRCs,
// truncated files and write errors (a failing sink, /dev/full).
#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "grasp/mcap/file.hpp"
#include "grasp/mcap/reader.hpp"
#include "grasp/mcap/writer.hpp"
#include "grasp/proto/frame.hpp"

namespace grasp::mcap {
namespace {

using Bytes = std::vector<std::uint8_t>;

Bytes payload(std::size_t n, std::uint8_t seed) {
  Bytes b(n);
  for (std::size_t i = 0; i < n; ++i) b[i] = static_cast<std::uint8_t>(seed + i * 7);
  return b;
}

// A sink that keeps its bytes in a vector it shares with the test, failing after `limit` bytes.
class SharedSink : public Sink {
 public:
  SharedSink(Bytes& out, std::size_t limit) : out_(out), limit_(limit) {}
  Status write(std::span<const std::uint8_t> b) override {
    if (out_.size() + b.size() > limit_) {
      out_.insert(out_.end(), b.begin(), b.begin() + static_cast<std::ptrdiff_t>(limit_ - out_.size()));
      return make_error(ErrorCode::kIo, "disk full");
    }
    out_.insert(out_.end(), b.begin(), b.end());
    return {};
  }

 private:
  Bytes& out_;
  std::size_t limit_;
};

struct Written {
  Bytes bytes;
  Statistics stats;
  Status close_status;
};

// Two channels, `n` messages of `size` bytes alternating between them.
Written write_file(std::size_t n, std::size_t size, std::size_t chunk_size = 4096,
                   std::size_t limit = static_cast<std::size_t>(-1)) {
  Written w;
  auto writer = Writer::open(std::make_unique<SharedSink>(w.bytes, limit), {"", "grasp-test", chunk_size});
  if (!writer) {
    w.close_status = writer.error();
    return w;
  }
  auto& wr = **writer;
  const std::string schema = R"({"type":"object"})";
  auto sid =
      wr.add_schema("test.Thing", "jsonschema", {reinterpret_cast<const std::uint8_t*>(schema.data()), schema.size()});
  auto a = sid ? wr.add_channel(*sid, "/a", "json", {{"robot", "r1"}}) : Result<std::uint16_t>(sid.error());
  auto b = sid ? wr.add_channel(*sid, "/b", "json") : Result<std::uint16_t>(sid.error());
  for (std::size_t i = 0; i < n && a && b; ++i) {
    if (!wr.write(i % 2 == 0 ? *a : *b, 1'000 + i, 500 + i, payload(size, static_cast<std::uint8_t>(i)))) break;
  }
  w.close_status = wr.close();
  w.stats = wr.statistics();
  return w;
}

struct ReadBack {
  std::vector<Message> messages;
  StreamReader* reader = nullptr;
};

std::vector<Message> read_all(StreamReader& r, Status& status) {
  std::vector<Message> out;
  for (;;) {
    auto m = r.next();
    if (!m) {
      status = m.error();
      return out;
    }
    if (!*m) return out;
    out.push_back(std::move(**m));
  }
}

std::uint64_t le64(const Bytes& b, std::size_t at) {
  std::uint64_t v = 0;
  for (int i = 7; i >= 0; --i) v = (v << 8) | b[at + static_cast<std::size_t>(i)];
  return v;
}

TEST(McapWriter, RoundTripsSchemasChannelsAndMessagesInOrder) {
  const auto w = write_file(50, 300);
  ASSERT_TRUE(w.close_status) << w.close_status.error().describe();
  MemorySource src(w.bytes);
  StreamReader r(src);
  Status st;
  const auto msgs = read_all(r, st);
  ASSERT_TRUE(st) << st.error().describe();
  EXPECT_FALSE(r.truncated());
  ASSERT_EQ(msgs.size(), 50u);
  for (std::size_t i = 0; i < msgs.size(); ++i) {
    EXPECT_EQ(msgs[i].channel_id, i % 2 == 0 ? 1 : 2);
    EXPECT_EQ(msgs[i].sequence, i / 2);
    EXPECT_EQ(msgs[i].log_time_ns, 1'000 + i);
    EXPECT_EQ(msgs[i].publish_time_ns, 500 + i);
    EXPECT_EQ(msgs[i].data, payload(300, static_cast<std::uint8_t>(i)));
  }
  ASSERT_EQ(r.schemas().size(), 1u);
  EXPECT_EQ(r.schemas().at(1).name, "test.Thing");
  ASSERT_EQ(r.channels().size(), 2u);
  EXPECT_EQ(r.channel("/a")->metadata.at("robot"), "r1");
  ASSERT_TRUE(r.statistics().has_value());
  EXPECT_EQ(r.statistics()->message_count, 50u);
  EXPECT_EQ(r.statistics()->channel_message_counts.at(2), 25u);
  EXPECT_EQ(r.statistics()->chunk_count, r.chunks());
  EXPECT_EQ(r.statistics()->message_start_time_ns, 1'000u);
  EXPECT_EQ(r.statistics()->message_end_time_ns, 1'049u);
}

TEST(McapWriter, FileHasMagicAtBothEndsAndAFooterWithAValidSummaryCrc) {
  const auto w = write_file(10, 100);
  ASSERT_TRUE(w.close_status);
  const Bytes& b = w.bytes;
  ASSERT_GT(b.size(), 2 * kMagic.size() + 29);
  EXPECT_TRUE(std::equal(kMagic.begin(), kMagic.end(), b.begin()));
  EXPECT_TRUE(std::equal(kMagic.begin(), kMagic.end(), b.end() - 8));
  EXPECT_EQ(b[8], static_cast<std::uint8_t>(Opcode::kHeader));
  const std::size_t footer = b.size() - 8 - 29;
  ASSERT_EQ(b[footer], static_cast<std::uint8_t>(Opcode::kFooter));
  EXPECT_EQ(le64(b, footer + 1), 20u);
  const std::uint64_t summary_start = le64(b, footer + 9);
  const std::uint64_t offsets_start = le64(b, footer + 17);
  ASSERT_LT(summary_start, offsets_start);
  ASSERT_LT(offsets_start, footer);
  EXPECT_EQ(b[summary_start], static_cast<std::uint8_t>(Opcode::kSchema));
  EXPECT_EQ(b[offsets_start], static_cast<std::uint8_t>(Opcode::kSummaryOffset));
  // DataEnd ends the data section right before the summary, holding the data section's CRC.
  ASSERT_EQ(b[summary_start - 13], static_cast<std::uint8_t>(Opcode::kDataEnd));
  std::uint32_t data_crc = 0;
  std::memcpy(&data_crc, &b[summary_start - 4], 4);
  EXPECT_EQ(data_crc, proto::crc32(std::span(b).first(summary_start - 13)));
  std::uint32_t summary_crc = 0;
  std::memcpy(&summary_crc, &b[footer + 25], 4);
  EXPECT_EQ(summary_crc, proto::crc32(std::span(b).subspan(summary_start, footer + 25 - summary_start)));
}

TEST(McapWriter, ClosesAChunkOnceItReachesTheChunkSize) {
  const auto w = write_file(100, 1000, 4096);
  ASSERT_TRUE(w.close_status);
  // About four 1 KB messages per 4 KB chunk.
  EXPECT_GE(w.stats.chunk_count, 20u);
  EXPECT_LE(w.stats.chunk_count, 34u);
  MemorySource src(w.bytes);
  StreamReader r(src);
  Status st;
  EXPECT_EQ(read_all(r, st).size(), 100u);
  EXPECT_EQ(r.chunks(), w.stats.chunk_count);
}

TEST(McapReader, RejectsAChunkWhoseBytesChanged) {
  auto w = write_file(10, 200);
  ASSERT_TRUE(w.close_status);
  // Flip one payload byte of the first message (inside the first chunk, after the channels).
  const Bytes orig = payload(200, 0);
  auto it = std::search(w.bytes.begin(), w.bytes.end(), orig.begin(), orig.end());
  ASSERT_NE(it, w.bytes.end());
  *(it + 50) ^= 0x01;
  MemorySource src(w.bytes);
  StreamReader r(src);
  Status st;
  read_all(r, st);
  ASSERT_FALSE(st);
  EXPECT_EQ(st.error().code, ErrorCode::kBadCrc);
}

TEST(McapReader, ReadsEveryCompleteChunkOfATruncatedFile) {
  const auto w = write_file(40, 500, 2048);
  ASSERT_TRUE(w.close_status);
  std::size_t last = 0;
  for (std::size_t len = kMagic.size(); len < w.bytes.size(); len += 97) {
    const std::span<const std::uint8_t> cut(w.bytes.data(), len);
    MemorySource src(cut);
    StreamReader r(src);
    Status st;
    const auto msgs = read_all(r, st);
    ASSERT_TRUE(st) << "cut at " << len << ": " << st.error().describe();
    EXPECT_TRUE(r.truncated()) << len;
    EXPECT_GE(msgs.size(), last) << len;
    for (std::size_t i = 0; i < msgs.size(); ++i) EXPECT_EQ(msgs[i].data, payload(500, static_cast<std::uint8_t>(i)));
    last = msgs.size();
  }
  EXPECT_GE(last, 36u);  // all but the last chunk's
}

TEST(McapReader, RejectsAFileWithoutTheMagic) {
  const Bytes junk = {'n', 'o', 't', ' ', 'm', 'c', 'a', 'p', 0, 0};
  MemorySource src(junk);
  StreamReader r(src);
  auto m = r.next();
  ASSERT_FALSE(m);
  EXPECT_EQ(m.error().code, ErrorCode::kBadMagic);
}

TEST(McapWriter, AFailingSinkStopsTheRecordingWithANamedErrorAndKeepsCompleteChunks) {
  const auto full = write_file(60, 500, 2048);
  const std::size_t limit = full.bytes.size() / 2;
  const auto w = write_file(60, 500, 2048, limit);
  ASSERT_FALSE(w.close_status);
  EXPECT_EQ(w.close_status.error().code, ErrorCode::kIo);
  EXPECT_NE(w.close_status.error().message.find("mcap: write failed at byte"), std::string::npos)
      << w.close_status.error().message;
  EXPECT_NE(w.close_status.error().message.find("disk full"), std::string::npos);
  EXPECT_EQ(w.bytes.size(), limit);
  MemorySource src(w.bytes);
  StreamReader r(src);
  Status st;
  const auto msgs = read_all(r, st);
  ASSERT_TRUE(st) << st.error().describe();
  EXPECT_TRUE(r.truncated());
  EXPECT_GT(msgs.size(), 20u);
  EXPECT_LT(msgs.size(), 60u);
}

TEST(McapWriter, WritesAfterAnErrorFailWithTheFirstError) {
  Bytes out;
  auto w = Writer::open(std::make_unique<SharedSink>(out, 200), {"", "t", 1024});
  ASSERT_TRUE(w);
  const Bytes schema = {'{', '}'};
  auto sid = (*w)->add_schema("s", "jsonschema", schema);
  ASSERT_TRUE(sid);
  auto ch = (*w)->add_channel(*sid, "/x", "json");
  ASSERT_TRUE(ch);
  Status first;
  for (int i = 0; i < 10 && first; ++i) first = (*w)->write(*ch, 1, 1, payload(600, 1));
  ASSERT_FALSE(first);
  const Status again = (*w)->write(*ch, 2, 2, payload(10, 1));
  ASSERT_FALSE(again);
  EXPECT_EQ(again.error().message, first.error().message);
  EXPECT_FALSE((*w)->close());
  EXPECT_EQ(out.size(), 200u);
}

TEST(McapFileSink, DevFullGivesANoSpaceErrorNamingTheFile) {
  auto sink = FileSink::create("/dev/full");
  ASSERT_TRUE(sink.ok()) << sink.error().describe();  // /dev/full exists on every Linux
  auto w = Writer::open(std::move(*sink), {"", "t", 1024});
  Status st = w ? Status() : Status(w.error());
  if (w) {
    auto sid = (*w)->add_schema("s", "jsonschema", Bytes{'{', '}'});
    auto ch = sid ? (*w)->add_channel(*sid, "/x", "json") : Result<std::uint16_t>(sid.error());
    for (int i = 0; i < 200 && st && ch; ++i) st = (*w)->write(*ch, 1, 1, payload(4000, 2));
    const Status c = (*w)->close();
    if (st) st = c;
  }
  ASSERT_FALSE(st);
  EXPECT_EQ(st.error().code, ErrorCode::kIo);
  EXPECT_NE(st.error().message.find("/dev/full"), std::string::npos) << st.error().message;
  EXPECT_NE(st.error().message.find(std::strerror(ENOSPC)), std::string::npos) << st.error().message;
}

TEST(McapFileSink, FileRoundTripsThroughFileSource) {
  const std::string path = ::testing::TempDir() + "/mcap_file_test.mcap";
  {
    auto sink = FileSink::create(path);
    ASSERT_TRUE(sink);
    auto w = Writer::open(std::move(*sink));
    ASSERT_TRUE(w);
    auto sid = (*w)->add_schema("s", "jsonschema", Bytes{'{', '}'});
    ASSERT_TRUE(sid);
    auto ch = (*w)->add_channel(*sid, "/x", "json");
    ASSERT_TRUE(ch);
    for (int i = 0; i < 5; ++i) ASSERT_TRUE((*w)->write(*ch, 10 + i, 5, payload(100, 3)));
    ASSERT_TRUE((*w)->close());
  }
  auto src = FileSource::open(path);
  ASSERT_TRUE(src);
  StreamReader r(**src);
  Status st;
  EXPECT_EQ(read_all(r, st).size(), 5u);
  EXPECT_TRUE(st);
  EXPECT_FALSE(r.truncated());
  std::remove(path.c_str());
}

}  // namespace
}  // namespace grasp::mcap
