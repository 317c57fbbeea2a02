#pragma once
// Helpers for the wire-protocol tests: deterministic encoders, whole-stream decoding and a
// printable summary of each decoder result so chunkings can be compared.

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "grasp/proto/frame.hpp"

namespace grasp::proto::testing {

inline std::vector<std::uint8_t> test_key(std::uint8_t salt = 0) {
  std::vector<std::uint8_t> k(32);
  for (std::size_t i = 0; i < k.size(); ++i) k[i] = static_cast<std::uint8_t>(i * 7 + salt);
  return k;
}

inline std::vector<std::uint8_t> bytes(std::string_view s) { return {s.begin(), s.end()}; }

// A clock the test moves by hand.
struct ManualClock {
  std::shared_ptr<std::uint64_t> now = std::make_shared<std::uint64_t>(1'000'000);
  std::function<std::uint64_t()> fn() const {
    auto p = now;
    return [p] { return *p; };
  }
};

inline Encoder make_encoder(std::vector<std::uint8_t> psk = {}, std::uint8_t link = 0,
                            std::function<std::uint64_t()> clock = nullptr, std::uint32_t first_seq = 0) {
  EncoderConfig c;
  c.psk = std::move(psk);
  c.link_id = link;
  c.first_sequence = first_seq;
  c.clock_us = clock ? std::move(clock) : [] { return std::uint64_t{1'000'000}; };
  auto e = Encoder::create(std::move(c));
  return std::move(e).value();
}

inline Decoder make_decoder(std::vector<std::uint8_t> psk = {}, std::uint32_t max_payload = kDefaultMaxPayload,
                            std::shared_ptr<ReplayWindow> replay = nullptr) {
  DecoderConfig c;
  c.psk = std::move(psk);
  c.max_payload = max_payload;
  c.replay = std::move(replay);
  auto d = Decoder::create(std::move(c));
  return std::move(d).value();
}

// "ok <type> seq=<n> len=<n> crc=<payload crc> auth=<0|1>" or "err <code>".
inline std::string summarize(const Result<RawMessage>& r) {
  if (!r.ok()) return "err " + std::string(to_string(r.error().code));
  const RawMessage& m = r.value();
  return "ok " + std::string(to_string(m.header.type)) + " seq=" + std::to_string(m.header.sequence) +
         " len=" + std::to_string(m.payload.size()) + " crc=" + std::to_string(crc32(m.payload)) +
         " auth=" + std::to_string(m.authenticated ? 1 : 0);
}

// Feed `stream` in chunks of the given sizes (cycled), draining after each feed.
inline std::vector<std::string> decode_chunked(Decoder& d, const std::vector<std::uint8_t>& stream,
                                               const std::vector<std::size_t>& chunks) {
  std::vector<std::string> out;
  std::size_t pos = 0;
  std::size_t ci = 0;
  while (pos < stream.size()) {
    std::size_t n = std::min(chunks[ci++ % chunks.size()], stream.size() - pos);
    while (n > 0) {
      const std::size_t k = d.feed(stream.data() + pos, n);
      pos += k;
      n -= k;
      while (auto r = d.next()) out.push_back(summarize(*r));
    }
  }
  while (auto r = d.next()) out.push_back(summarize(*r));
  return out;
}

inline std::vector<std::string> decode_all(Decoder& d, const std::vector<std::uint8_t>& stream) {
  return decode_chunked(d, stream, {stream.empty() ? 1 : stream.size()});
}

inline void append(std::vector<std::uint8_t>& dst, const std::vector<std::uint8_t>& src) {
  dst.insert(dst.end(), src.begin(), src.end());
}

// Rewrite the CRC of an unsigned frame after the test edited its header or payload.
inline void fix_crc(std::vector<std::uint8_t>& frame) {
  const FrameHeader h = read_header(frame.data());
  const std::size_t n = kHeaderSize + h.payload_len;
  const std::uint32_t c = crc32(std::span<const std::uint8_t>(frame.data(), n));
  for (int i = 0; i < 4; ++i) frame[n + i] = static_cast<std::uint8_t>(c >> (8 * i));
}

}  // namespace grasp::proto::testing
