#include "grasp/proto/frame.hpp"

#include <algorithm>
#include <chrono>
#include <cstring>
#include <limits>

#if GRASP_PROTO_HAVE_ZLIB
#include <zlib.h>
#endif

#include "frame_tag.hpp"

namespace grasp::proto {

namespace {

constexpr std::size_t kFeedSlack = std::size_t{64} * 1024;
constexpr std::uint32_t kMaxConfigurablePayload = 1u << 30;  // 1 GiB

void put_u32(std::uint8_t* p, std::uint32_t v) noexcept {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
void put_u64(std::uint8_t* p, std::uint64_t v) noexcept {
  for (int i = 0; i < 8; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
std::uint32_t get_u32(const std::uint8_t* p) noexcept {
  return static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8) |
         (static_cast<std::uint32_t>(p[2]) << 16) | (static_cast<std::uint32_t>(p[3]) << 24);
}
std::uint64_t get_u64(const std::uint8_t* p) noexcept {
  std::uint64_t v = 0;
  for (int i = 7; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}

std::uint64_t unix_time_us() {
  using namespace std::chrono;
  return static_cast<std::uint64_t>(duration_cast<microseconds>(system_clock::now().time_since_epoch()).count());
}

Status check_psk(const std::vector<std::uint8_t>& psk, TagAlgorithm tag) {
  if (psk.empty()) return {};
  if (tag == TagAlgorithm::kChaCha20Poly1305) {
    if (psk.size() != kPoly1305KeySize) {
      return make_error(ErrorCode::kInvalidArgument, "psk: a ChaCha20-Poly1305 key must be exactly " +
                                                         std::to_string(kPoly1305KeySize) + " bytes, got " +
                                                         std::to_string(psk.size()));
    }
    return {};
  }
  if (tag != TagAlgorithm::kHmacSha256) {
    return make_error(ErrorCode::kInvalidArgument,
                      "tag: unknown algorithm " + std::to_string(static_cast<unsigned>(tag)));
  }
  if (psk.size() < kMinPskSize) {
    return make_error(ErrorCode::kInvalidArgument, "psk: must be at least " + std::to_string(kMinPskSize) +
                                                       " bytes, got " + std::to_string(psk.size()));
  }
  return {};
}

// Null for an unsigned codec (empty key). Checks the key for the algorithm first.
Result<std::unique_ptr<detail::FrameTag>> make_tagger(const std::vector<std::uint8_t>& psk, TagAlgorithm tag) {
  if (Status s = check_psk(psk, tag); !s) return s.error();
  if (psk.empty()) return std::unique_ptr<detail::FrameTag>();
  auto t = detail::make_frame_tag(tag, psk);
  if (!t) return make_error(ErrorCode::kInternal, "psk: OpenSSL " + std::string(to_string(tag)) + " unavailable");
  return t;
}

int hex_digit(char c) noexcept {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

}  // namespace

// ---- free functions ---------------------------------------------------------------------

std::string_view to_string(MessageType type) noexcept {
  switch (type) {
    case MessageType::kHello:
      return "hello";
    case MessageType::kHelloAck:
      return "hello_ack";
    case MessageType::kFrame:
      return "frame";
    case MessageType::kDetections:
      return "detections";
    case MessageType::kTask:
      return "task";
    case MessageType::kTelemetry:
      return "telemetry";
    case MessageType::kHeartbeat:
      return "heartbeat";
    case MessageType::kError:
      return "error";
  }
  return "unknown";
}

bool is_known_message_type(std::uint8_t raw) noexcept { return raw >= 1 && raw <= kMaxMessageType; }

void write_header(const FrameHeader& h, std::uint8_t* out) noexcept {
  std::memcpy(out, kMagic.data(), kMagic.size());
  out[kOffVersion] = h.version;
  out[kOffType] = static_cast<std::uint8_t>(h.type);
  out[kOffFlags] = h.flags;
  out[kOffLink] = h.link_id;
  put_u32(out + kOffSequence, h.sequence);
  put_u64(out + kOffTimestamp, h.timestamp_us);
  put_u32(out + kOffLength, h.payload_len);
}

FrameHeader read_header(const std::uint8_t* in) noexcept {
  FrameHeader h;
  h.version = in[kOffVersion];
  h.type = static_cast<MessageType>(in[kOffType]);
  h.flags = in[kOffFlags];
  h.link_id = in[kOffLink];
  h.sequence = get_u32(in + kOffSequence);
  h.timestamp_us = get_u64(in + kOffTimestamp);
  h.payload_len = get_u32(in + kOffLength);
  return h;
}

std::uint32_t detail::crc32_portable(std::span<const std::uint8_t> data, std::uint32_t crc) noexcept {
  // Table-driven reflected CRC-32, polynomial 0xEDB88320 (the same values as zlib's crc32).
  static const auto table = [] {
    std::array<std::uint32_t, 256> t{};
    for (std::uint32_t i = 0; i < 256; ++i) {
      std::uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1u) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      t[i] = c;
    }
    return t;
  }();
  std::uint32_t c = crc ^ 0xFFFFFFFFu;
  for (std::uint8_t b : data) c = table[(c ^ b) & 0xFFu] ^ (c >> 8);
  return c ^ 0xFFFFFFFFu;
}

std::uint32_t crc32(std::span<const std::uint8_t> data, std::uint32_t crc) noexcept {
#if GRASP_PROTO_HAVE_ZLIB
  const std::uint8_t* p = data.data();
  std::size_t n = data.size();
  uLong c = crc;
  while (n > 0) {
    const auto chunk = static_cast<uInt>(std::min<std::size_t>(n, 1u << 30));
    c = ::crc32(c, p, chunk);
    p += chunk;
    n -= chunk;
  }
  return static_cast<std::uint32_t>(c);
#else
  return detail::crc32_portable(data, crc);
#endif
}

Result<std::vector<std::uint8_t>> parse_psk_hex(std::string_view hex) {
  while (!hex.empty() && (hex.back() == '\n' || hex.back() == '\r' || hex.back() == ' ')) hex.remove_suffix(1);
  if (hex.size() % 2 != 0) return make_error(ErrorCode::kInvalidArgument, "psk: hex must have an even length");
  std::vector<std::uint8_t> key(hex.size() / 2);
  for (std::size_t i = 0; i < key.size(); ++i) {
    const int hi = hex_digit(hex[2 * i]);
    const int lo = hex_digit(hex[2 * i + 1]);
    if (hi < 0 || lo < 0) {
      return make_error(ErrorCode::kInvalidArgument, "psk: not a hex digit at offset " + std::to_string(2 * i));
    }
    key[i] = static_cast<std::uint8_t>(hi * 16 + lo);
  }
  if (key.size() < kMinPskSize) {
    return make_error(ErrorCode::kInvalidArgument, "psk: must be at least " + std::to_string(kMinPskSize) +
                                                       " bytes, got " + std::to_string(key.size()));
  }
  return key;
}

std::string_view to_string(TagAlgorithm algorithm) noexcept {
  switch (algorithm) {
    case TagAlgorithm::kHmacSha256:
      return "hmac-sha256";
    case TagAlgorithm::kChaCha20Poly1305:
      return "chacha20-poly1305";
  }
  return "unknown";
}

// ---- Encoder ----------------------------------------------------------------------------

struct Encoder::Impl {
  EncoderConfig config;
  std::uint32_t sequence = 0;
  std::uint64_t last_timestamp_us = 0;
  bool sent_any = false;
  std::unique_ptr<detail::FrameTag> tagger;
};

Encoder::Encoder() : impl_(std::make_unique<Impl>()) { impl_->config.clock_us = unix_time_us; }

Result<Encoder> Encoder::create(EncoderConfig config) {
  auto tagger = make_tagger(config.psk, config.tag);
  if (!tagger) return tagger.error();
  Encoder e;
  if (!config.clock_us) config.clock_us = unix_time_us;
  e.impl_->sequence = config.first_sequence;
  e.impl_->tagger = std::move(tagger).value();
  e.impl_->config = std::move(config);
  return e;
}

Encoder::Encoder(Encoder&&) noexcept = default;
Encoder& Encoder::operator=(Encoder&&) noexcept = default;
Encoder::~Encoder() = default;

bool Encoder::signing() const noexcept { return impl_->tagger != nullptr; }
TagAlgorithm Encoder::tag_algorithm() const noexcept { return impl_->config.tag; }
std::uint32_t Encoder::next_sequence() const noexcept { return impl_->sequence; }
std::uint8_t Encoder::link_id() const noexcept { return impl_->config.link_id; }
std::size_t Encoder::frame_size(std::size_t payload_len) const noexcept {
  return proto::frame_size(payload_len, signing());
}

Result<std::size_t> Encoder::encode_into(MessageType type, std::span<const std::span<const std::uint8_t>> parts,
                                         std::span<std::uint8_t> out) {
  std::size_t len = 0;
  for (const auto& p : parts) len += p.size();
  if (len > std::numeric_limits<std::uint32_t>::max()) {
    return make_error(ErrorCode::kTooLarge, "payload: " + std::to_string(len) + " bytes do not fit a u32 length");
  }
  const std::size_t need = frame_size(len);
  if (out.size() < need) {
    return make_error(ErrorCode::kInvalidArgument, "out: buffer holds " + std::to_string(out.size()) +
                                                       " bytes, the frame needs " + std::to_string(need));
  }
  std::uint64_t ts = impl_->config.clock_us();
  ts = std::max(ts, impl_->last_timestamp_us);  // never decreasing: a stepped-back clock must not look like a replay
  const bool poly = signing() && impl_->config.tag == TagAlgorithm::kChaCha20Poly1305;
  if (poly && impl_->sent_any && ts == impl_->last_timestamp_us) {
    // F16's nonce is (timestamp, sequence): a strictly increasing timestamp keeps it unique even
    // after the sequence wraps. A frame a microsecond late is harmless; a repeated nonce is not.
    if (ts == std::numeric_limits<std::uint64_t>::max()) {
      return make_error(ErrorCode::kInternal, "timestamp: the clock is at its maximum, no fresh nonce is left");
    }
    ++ts;
  }

  FrameHeader h;
  h.type = type;
  h.flags = signing() ? static_cast<std::uint8_t>(kFlagSigned | (poly ? kFlagPoly1305 : 0)) : 0;
  h.link_id = impl_->config.link_id;
  h.sequence = impl_->sequence;
  h.timestamp_us = ts;
  h.payload_len = static_cast<std::uint32_t>(len);
  std::uint8_t* p = out.data();
  write_header(h, p);
  std::size_t off = kHeaderSize;
  for (const auto& part : parts) {
    if (!part.empty()) std::memcpy(p + off, part.data(), part.size());
    off += part.size();
  }
  const std::span<const std::uint8_t> covered(p, kHeaderSize + len);
  put_u32(p + off, crc32(covered));
  off += kCrcSize;
  if (signing()) {
    if (!impl_->tagger->tag(h, covered, std::span<std::uint8_t>(p + off, kTagSize))) {
      return make_error(ErrorCode::kInternal,
                        std::string(to_string(impl_->config.tag)) + ": OpenSSL failed to compute the tag");
    }
    off += kTagSize;
  }
  impl_->last_timestamp_us = ts;
  impl_->sent_any = true;
  ++impl_->sequence;
  return off;
}

Status Encoder::encode_into(MessageType type, std::span<const std::span<const std::uint8_t>> parts,
                            std::vector<std::uint8_t>& out) {
  std::size_t len = 0;
  for (const auto& p : parts) len += p.size();
  if (len > std::numeric_limits<std::uint32_t>::max()) {
    return make_error(ErrorCode::kTooLarge, "payload: " + std::to_string(len) + " bytes do not fit a u32 length");
  }
  out.resize(frame_size(len));
  auto r = encode_into(type, parts, std::span<std::uint8_t>(out));
  if (!r) {
    out.clear();
    return r.error();
  }
  return {};
}

Status Encoder::encode_into(MessageType type, std::span<const std::uint8_t> payload, std::vector<std::uint8_t>& out) {
  const std::span<const std::uint8_t> parts[1] = {payload};
  return encode_into(type, std::span<const std::span<const std::uint8_t>>(parts), out);
}

std::vector<std::uint8_t> Encoder::encode(MessageType type, std::span<const std::uint8_t> payload) {
  std::vector<std::uint8_t> out;
  if (!encode_into(type, payload, out)) out.clear();
  return out;
}

// ---- ReplayWindow -----------------------------------------------------------------------

Status ReplayWindow::check(std::uint8_t link_id, std::uint64_t timestamp_us, std::uint32_t sequence) const {
  auto it = last_.find(link_id);
  if (it == last_.end()) return {};
  const Last& l = it->second;
  if (timestamp_us > l.timestamp_us) return {};
  if (timestamp_us == l.timestamp_us && static_cast<std::int32_t>(sequence - l.sequence) > 0) return {};
  return make_error(ErrorCode::kReplay, "link " + std::to_string(link_id) + ": timestamp " +
                                            std::to_string(timestamp_us) + " us, sequence " + std::to_string(sequence) +
                                            " is not newer than the last accepted (" + std::to_string(l.timestamp_us) +
                                            " us, " + std::to_string(l.sequence) + ")");
}

Status ReplayWindow::check_and_update(std::uint8_t link_id, std::uint64_t timestamp_us, std::uint32_t sequence) {
  if (Status s = check(link_id, timestamp_us, sequence); !s) return s;
  last_[link_id] = Last{timestamp_us, sequence};
  return {};
}

// ---- Decoder ----------------------------------------------------------------------------

std::uint64_t DecoderStats::total_errors() const noexcept {
  std::uint64_t n = 0;
  for (auto e : errors_by_code) n += e;
  return n;
}

struct Decoder::Impl {
  DecoderConfig config;
  std::unique_ptr<detail::FrameTag> tagger;
  std::vector<std::uint8_t> buf;
  std::size_t head = 0;     // first undecoded byte in buf
  bool in_garbage = false;  // an error was reported and no frame was delivered since
  DecoderStats stats;
  std::size_t limit = 0;

  Error fail(ErrorCode code, std::string message, std::size_t skip) {
    head += skip;
    stats.bytes_discarded += skip;
    stats.errors_by_code[static_cast<std::size_t>(code)]++;
    in_garbage = true;
    return make_error(code, std::move(message));
  }

  // The checks of a frame whose extent is trusted (its CRC matched): type, flags and, with a
  // key, tag and replay. A rejected frame (`total` bytes) is skipped whole. Returns whether the
  // frame was authenticated.
  Result<bool> check_trusted(const FrameHeader& h, const std::uint8_t* p, std::span<const std::uint8_t> covered,
                             std::size_t total);
};

Result<bool> Decoder::Impl::check_trusted(const FrameHeader& h, const std::uint8_t* p,
                                          std::span<const std::uint8_t> covered, std::size_t total) {
  Impl& d = *this;
  if (!is_known_message_type(static_cast<std::uint8_t>(h.type))) {
    return d.fail(ErrorCode::kUnknownType,
                  "type: unknown message type " + std::to_string(static_cast<unsigned>(h.type)), total);
  }
  const auto hex_flags = [&] {
    return std::string("0x") + "0123456789abcdef"[h.flags >> 4] + "0123456789abcdef"[h.flags & 15];
  };
  if ((h.flags & kReservedFlagsMask) != 0) {
    return d.fail(ErrorCode::kUnsupported, "flags: reserved bits set (" + hex_flags() + ")", total);
  }
  if (h.is_poly1305() && !h.is_signed()) {
    return d.fail(ErrorCode::kUnsupported, "flags: the poly1305 bit without the signed bit (" + hex_flags() + ")",
                  total);
  }
  if (!d.tagger) return false;
  if (!h.is_signed()) {
    return d.fail(ErrorCode::kBadAuth, "unauthenticated: unsigned frame while a pre-shared key is configured", total);
  }
  const TagAlgorithm got_alg = h.is_poly1305() ? TagAlgorithm::kChaCha20Poly1305 : TagAlgorithm::kHmacSha256;
  if (got_alg != d.config.tag) {
    return d.fail(ErrorCode::kBadAuth,
                  "tag: frame " + std::to_string(h.sequence) + " is tagged with " + std::string(to_string(got_alg)) +
                      ", this link expects " + std::string(to_string(d.config.tag)),
                  total);
  }
  const std::span<const std::uint8_t> tag(p + kHeaderSize + h.payload_len + kCrcSize, kTagSize);
  if (!d.tagger->verify(h, covered, tag)) {
    return d.fail(ErrorCode::kBadAuth,
                  std::string(got_alg == TagAlgorithm::kHmacSha256 ? "hmac" : "poly1305") + ": tag of frame " +
                      std::to_string(h.sequence) + " does not verify",
                  total);
  }
  if (Status s = d.config.replay->check_and_update(h.link_id, h.timestamp_us, h.sequence); !s) {
    return d.fail(ErrorCode::kReplay, "replay: " + s.error().message, total);
  }
  return true;
}

Decoder::Decoder() : impl_(std::make_unique<Impl>()) {
  impl_->config = DecoderConfig{};
  impl_->config.replay = std::make_shared<ReplayWindow>();
  impl_->limit = proto::frame_size(impl_->config.max_payload, true) + kFeedSlack;
}

Result<Decoder> Decoder::create(DecoderConfig config) {
  auto tagger = make_tagger(config.psk, config.tag);
  if (!tagger) return tagger.error();
  if (config.max_payload == 0 || config.max_payload > kMaxConfigurablePayload) {
    return make_error(ErrorCode::kInvalidArgument, "max_payload: must be in [1, " +
                                                       std::to_string(kMaxConfigurablePayload) + "], got " +
                                                       std::to_string(config.max_payload));
  }
  Decoder d;
  if (!config.replay) config.replay = std::make_shared<ReplayWindow>();
  d.impl_->tagger = std::move(tagger).value();
  d.impl_->limit = proto::frame_size(config.max_payload, true) + kFeedSlack;
  d.impl_->config = std::move(config);
  return d;
}

Decoder::Decoder(Decoder&&) noexcept = default;
Decoder& Decoder::operator=(Decoder&&) noexcept = default;
Decoder::~Decoder() = default;

const DecoderStats& Decoder::stats() const noexcept { return impl_->stats; }
std::size_t Decoder::buffered() const noexcept { return impl_->buf.size() - impl_->head; }
std::size_t Decoder::buffer_capacity() const noexcept { return impl_->buf.capacity(); }
std::size_t Decoder::buffer_limit() const noexcept { return impl_->limit; }
const DecoderConfig& Decoder::config() const noexcept { return impl_->config; }

void Decoder::reset() noexcept {
  impl_->buf.clear();
  impl_->head = 0;
  impl_->in_garbage = false;
}

std::size_t Decoder::feed(const std::uint8_t* data, std::size_t size) {
  Impl& d = *impl_;
  if (d.head > 0) {  // compact: only here, so views handed out by next_view() stay valid until now
    const std::size_t rest = d.buf.size() - d.head;
    if (rest > 0) std::memmove(d.buf.data(), d.buf.data() + d.head, rest);
    d.buf.resize(rest);
    d.head = 0;
    if (d.buf.capacity() > (1u << 20) && rest < d.buf.capacity() / 8) d.buf.shrink_to_fit();
  }
  if (data == nullptr || size == 0) return 0;
  const std::size_t room = d.limit > d.buf.size() ? d.limit - d.buf.size() : 0;
  const std::size_t take = std::min(size, room);
  d.buf.insert(d.buf.end(), data, data + take);
  d.stats.bytes_in += take;
  return take;
}

std::optional<Result<MessageView>> Decoder::next_view() {
  Impl& d = *impl_;
  for (;;) {
    const std::size_t avail = d.buf.size() - d.head;
    if (avail == 0) return std::nullopt;
    const std::uint8_t* p = d.buf.data() + d.head;

    // 1. Sync on the magic. A partial magic at the end waits for more bytes.
    const std::size_t cmp = std::min(avail, kMagic.size());
    if (std::memcmp(p, kMagic.data(), cmp) != 0) {
      std::size_t skip = avail;
      for (std::size_t i = 1; i < avail; ++i) {
        const void* hit = std::memchr(p + i, kMagic[0], avail - i);
        if (hit == nullptr) break;
        i = static_cast<std::size_t>(static_cast<const std::uint8_t*>(hit) - p);
        if (std::memcmp(p + i, kMagic.data(), std::min(avail - i, kMagic.size())) == 0) {
          skip = i;
          break;
        }
      }
      if (d.in_garbage) {  // the run was already reported
        d.head += skip;
        d.stats.bytes_discarded += skip;
        continue;
      }
      return d.fail(ErrorCode::kBadMagic, "bytes before the next magic skipped (resyncing)", skip);
    }
    if (avail < kHeaderSize) return std::nullopt;

    // 2. Header checks that do not need the payload. On failure skip one byte and rescan:
    // the "header" may be garbage that happened to contain the magic.
    const FrameHeader h = read_header(p);
    if (h.version != kProtocolVersion) {
      return d.fail(ErrorCode::kBadVersion,
                    "version: expected " + std::to_string(kProtocolVersion) + ", got " + std::to_string(h.version), 1);
    }
    if (h.payload_len > d.config.max_payload) {
      return d.fail(ErrorCode::kTooLarge,
                    "payload_len: " + std::to_string(h.payload_len) + " exceeds the maximum " +
                        std::to_string(d.config.max_payload),
                    1);
    }
    const std::size_t total = frame_size(h.payload_len, h.is_signed());
    if (avail < total) return std::nullopt;

    // 3. CRC. A mismatch also means the length may be corrupt: skip one byte and rescan.
    const std::span<const std::uint8_t> covered(p, kHeaderSize + h.payload_len);
    const std::uint32_t want = get_u32(p + kHeaderSize + h.payload_len);
    const std::uint32_t got = crc32(covered);
    if (want != got) {
      return d.fail(ErrorCode::kBadCrc, "crc32: frame " + std::to_string(h.sequence) + " failed its checksum", 1);
    }

    // 4. The frame's extent is now trusted: a rejected frame is skipped whole.
    const Result<bool> authenticated = d.check_trusted(h, p, covered, total);
    if (!authenticated) return authenticated.error();

    d.head += total;
    d.in_garbage = false;
    d.stats.messages++;
    return Result<MessageView>(
        MessageView{h, std::span<const std::uint8_t>(p + kHeaderSize, h.payload_len), *authenticated});
  }
}

std::optional<Result<RawMessage>> Decoder::next() {
  auto v = next_view();
  if (!v) return std::nullopt;
  if (!v->ok()) return Result<RawMessage>(v->error());
  const MessageView& m = v->value();
  return Result<RawMessage>(
      RawMessage{m.header, std::vector<std::uint8_t>(m.payload.begin(), m.payload.end()), m.authenticated});
}

}  // namespace grasp::proto
