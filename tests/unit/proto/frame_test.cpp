// Framing and streaming-decoder rules of proto/PROTOCOL.md. Each suite is named after the
// rule it checks (RuleF01 tests rule F01, ...).
#include <openssl/core_names.h>
#include <openssl/evp.h>
#include <openssl/hmac.h>

#include <algorithm>
#include <cstring>
#include <random>

#include <gtest/gtest.h>

#include "grasp/proto/frame.hpp"
#include "proto_test_util.hpp"

namespace grasp::proto {
namespace {

using namespace grasp::proto::testing;

std::vector<std::uint8_t> heartbeat_payload() { return bytes(R"({"uptime_us":5})"); }

// ---- F01-F02: layout and magic ----------------------------------------------------------

TEST(RuleF01, HeaderIsTwentyFourLittleEndianBytesThenPayloadThenCrc) {
  Encoder e = make_encoder(
      {}, 7, [] { return std::uint64_t{0x0102030405060708}; }, 0x11223344);
  const auto f = e.encode(MessageType::kDetections, bytes("abc"));
  const std::vector<std::uint8_t> header = {'G',  'R',  'S',  'P',  1,    4,    0,    7,    0x44, 0x33, 0x22, 0x11,
                                            0x08, 0x07, 0x06, 0x05, 0x04, 0x03, 0x02, 0x01, 3,    0,    0,    0};
  ASSERT_EQ(f.size(), kHeaderSize + 3 + kCrcSize);
  EXPECT_EQ(std::vector<std::uint8_t>(f.begin(), f.begin() + 24), header);
  EXPECT_EQ(std::string(f.begin() + 24, f.begin() + 27), "abc");
  const std::uint32_t crc = crc32(std::span<const std::uint8_t>(f.data(), 27));
  EXPECT_EQ(f[27], crc & 0xFF);
  EXPECT_EQ(f[28], (crc >> 8) & 0xFF);
  EXPECT_EQ(f[29], (crc >> 16) & 0xFF);
  EXPECT_EQ(f[30], crc >> 24);
  const FrameHeader h = read_header(f.data());
  EXPECT_EQ(h.sequence, 0x11223344u);
  EXPECT_EQ(h.timestamp_us, 0x0102030405060708u);
  EXPECT_EQ(h.link_id, 7);
  EXPECT_EQ(h.payload_len, 3u);
  EXPECT_EQ(frame_size(3, false), f.size());
}

TEST(RuleF02, FramesStartWithMagicGRSPAndOtherMagicIsNotAFrame) {
  Encoder e = make_encoder();
  auto f = e.encode(MessageType::kHeartbeat, heartbeat_payload());
  EXPECT_EQ(std::string(f.begin(), f.begin() + 4), "GRSP");
  f[3] = 'Q';
  fix_crc(f);
  Decoder d = make_decoder();
  EXPECT_EQ(decode_all(d, f), std::vector<std::string>{"err bad_magic"});
  EXPECT_EQ(d.stats().messages, 0u);
}

// ---- F03-F05: version, type, flags ------------------------------------------------------

TEST(RuleF03, WrongVersionIsRejectedAndTheDecoderResyncs) {
  Encoder e = make_encoder();
  auto bad = e.encode(MessageType::kHeartbeat, heartbeat_payload());
  bad[kOffVersion] = 2;
  fix_crc(bad);
  auto stream = bad;
  append(stream, e.encode(MessageType::kHeartbeat, heartbeat_payload()));
  Decoder d = make_decoder();
  const auto out = decode_all(d, stream);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[0], "err bad_version");
  EXPECT_EQ(out[1].substr(0, 16), "ok heartbeat seq");
  EXPECT_EQ(d.stats().errors(ErrorCode::kBadVersion), 1u);
}

TEST(RuleF04, UnknownTypeWithValidCrcIsRejectedAndSkippedWhole) {
  Encoder e = make_encoder();
  std::vector<std::uint8_t> stream;
  for (std::uint8_t t : {std::uint8_t{0}, std::uint8_t{9}, std::uint8_t{200}}) {
    append(stream, e.encode(static_cast<MessageType>(t), heartbeat_payload()));
  }
  append(stream, e.encode(MessageType::kHeartbeat, heartbeat_payload()));
  Decoder d = make_decoder();
  const auto out = decode_all(d, stream);
  ASSERT_EQ(out.size(), 4u);
  EXPECT_EQ(out[0], "err unknown_type");
  EXPECT_EQ(out[1], "err unknown_type");
  EXPECT_EQ(out[2], "err unknown_type");
  EXPECT_EQ(out[3].substr(0, 18), "ok heartbeat seq=3");
  EXPECT_EQ(d.stats().errors(ErrorCode::kUnknownType), 3u);
  for (std::uint8_t t = 1; t <= kMaxMessageType; ++t) EXPECT_TRUE(is_known_message_type(t));
  EXPECT_FALSE(is_known_message_type(0));
  EXPECT_FALSE(is_known_message_type(kMaxMessageType + 1));
}

TEST(RuleF05, ReservedFlagBitsMustBeZero) {
  for (int bit = 2; bit < 8; ++bit) {
    Encoder e = make_encoder(test_key());
    auto f = e.encode(MessageType::kHeartbeat, heartbeat_payload());
    f[kOffFlags] = static_cast<std::uint8_t>(kFlagSigned | (1 << bit));
    fix_crc(f);
    Decoder d = make_decoder();
    auto out = decode_all(d, f);
    EXPECT_EQ(out, std::vector<std::string>{"err unsupported"}) << "bit " << bit;
  }
}

// ---- F06-F07: sequence and timestamp ----------------------------------------------------

TEST(RuleF06, SequenceIncrementsByOnePerFrameAndWraps) {
  Encoder e = make_encoder({}, 0, nullptr, 0xFFFFFFFEu);
  std::vector<std::uint32_t> seqs;
  seqs.reserve(3);
  for (int i = 0; i < 3; ++i) seqs.push_back(read_header(e.encode(MessageType::kHeartbeat, {}).data()).sequence);
  EXPECT_EQ(seqs, (std::vector<std::uint32_t>{0xFFFFFFFEu, 0xFFFFFFFFu, 0u}));
  EXPECT_EQ(e.next_sequence(), 1u);
}

TEST(RuleF07, TimestampIsMicrosecondsAndNeverDecreasesPerEncoder) {
  ManualClock clock;
  Encoder e = make_encoder({}, 0, clock.fn());
  *clock.now = 500;
  EXPECT_EQ(read_header(e.encode(MessageType::kHeartbeat, {}).data()).timestamp_us, 500u);
  *clock.now = 100;  // clock stepped back
  EXPECT_EQ(read_header(e.encode(MessageType::kHeartbeat, {}).data()).timestamp_us, 500u);
  *clock.now = 900;
  EXPECT_EQ(read_header(e.encode(MessageType::kHeartbeat, {}).data()).timestamp_us, 900u);

  Encoder real;  // default clock: Unix time in µs (after 2020-01-01)
  EXPECT_GT(read_header(real.encode(MessageType::kHeartbeat, {}).data()).timestamp_us, 1'577'836'800'000'000u);
}

// ---- F08: payload length ----------------------------------------------------------------

TEST(RuleF08, OversizeLengthIsRejectedFromTheHeaderBeforeAllocating) {
  FrameHeader h;
  h.type = MessageType::kFrame;
  h.payload_len = 0xFFFFFFFFu;
  std::vector<std::uint8_t> hdr(kHeaderSize);
  write_header(h, hdr.data());
  Decoder d = make_decoder();
  ASSERT_EQ(d.feed(hdr), kHeaderSize);  // only the header: no payload, no CRC yet
  auto r = d.next();
  ASSERT_TRUE(r.has_value());
  ASSERT_FALSE(r->ok());
  EXPECT_EQ(r->error().code, ErrorCode::kTooLarge);
  EXPECT_NE(r->error().message.find("payload_len: 4294967295 exceeds the maximum 4194304"), std::string::npos);
  EXPECT_LT(d.buffer_capacity(), 4096u);
  EXPECT_EQ(d.stats().errors(ErrorCode::kTooLarge), 1u);
}

TEST(RuleF08, ValidLengthDoesNotReserveTheDeclaredSize) {
  FrameHeader h;
  h.type = MessageType::kFrame;
  h.payload_len = kDefaultMaxPayload;  // allowed, but only 24 bytes have arrived
  std::vector<std::uint8_t> hdr(kHeaderSize);
  write_header(h, hdr.data());
  Decoder d = make_decoder();
  ASSERT_EQ(d.feed(hdr), kHeaderSize);
  EXPECT_FALSE(d.next().has_value());
  EXPECT_LT(d.buffer_capacity(), 4096u);  // capacity follows bytes received, not the length field
}

TEST(RuleF08, MaximumIsConfigurableAndInclusive) {
  Encoder e = make_encoder();
  Decoder d = make_decoder({}, 1000);
  std::vector<std::uint8_t> stream = e.encode(MessageType::kFrame, std::vector<std::uint8_t>(1000, 0xAB));
  append(stream, e.encode(MessageType::kFrame, std::vector<std::uint8_t>(1001, 0xAB)));
  append(stream, e.encode(MessageType::kHeartbeat, heartbeat_payload()));
  const auto out = decode_all(d, stream);
  ASSERT_EQ(out.size(), 3u);
  EXPECT_EQ(out[0].substr(0, 23), "ok frame seq=0 len=1000");
  EXPECT_EQ(out[1], "err too_large");
  EXPECT_EQ(out[2].substr(0, 18), "ok heartbeat seq=2");
  EXPECT_FALSE(Decoder::create(DecoderConfig{.max_payload = 0}).ok());
}

// ---- F09: CRC ---------------------------------------------------------------------------

TEST(RuleF09, Crc32IsZlibCompatible) {
  EXPECT_EQ(crc32(bytes("123456789")), 0xCBF43926u);
  EXPECT_EQ(crc32({}), 0u);
  // incremental == one shot
  const auto all = bytes("The quick brown fox jumps over the lazy dog");
  EXPECT_EQ(crc32(all), 0x414FA339u);
  const std::span<const std::uint8_t> s(all);
  EXPECT_EQ(crc32(s.subspan(10), crc32(s.first(10))), 0x414FA339u);
}

TEST(RuleF09, BuiltInFallbackMatchesCrc32) {
  EXPECT_EQ(detail::crc32_portable(bytes("123456789")), 0xCBF43926u);
  std::mt19937 rng(7);
  for (std::size_t n : {0, 1, 3, 64, 1000, 65537}) {
    std::vector<std::uint8_t> data(n);
    for (auto& b : data) b = static_cast<std::uint8_t>(rng());
    EXPECT_EQ(detail::crc32_portable(data), crc32(data)) << n;
    EXPECT_EQ(detail::crc32_portable(data, 0x12345678u), crc32(data, 0x12345678u)) << n;
  }
}

TEST(RuleF09, CorruptedHeaderPayloadOrCrcIsRejectedAndTheNextFrameDelivered) {
  Encoder e = make_encoder();
  const auto good = e.encode(MessageType::kHeartbeat, heartbeat_payload());
  for (std::size_t pos :
       {std::size_t{kOffSequence}, std::size_t{kOffTimestamp + 3}, kHeaderSize + 2, good.size() - 1}) {
    auto bad = good;
    bad[pos] ^= 0x10;
    auto stream = bad;
    append(stream, good);
    Decoder d = make_decoder();
    const auto out = decode_all(d, stream);
    ASSERT_EQ(out.size(), 2u) << "flipped byte " << pos;
    EXPECT_EQ(out[0], "err bad_crc") << "flipped byte " << pos;
    EXPECT_EQ(out[1].substr(0, 12), "ok heartbeat");
  }
}

// ---- F10-F15: signing and replay --------------------------------------------------------

TEST(RuleF10, SignedFramesCarryTruncatedHmacSha256OverHeaderAndPayload) {
  const auto key = test_key();
  Encoder e = make_encoder(key, 3);
  EXPECT_TRUE(e.signing());
  const auto payload = heartbeat_payload();
  const auto f = e.encode(MessageType::kHeartbeat, payload);
  ASSERT_EQ(f.size(), frame_size(payload.size(), true));
  EXPECT_EQ(f[kOffFlags], kFlagSigned);
  unsigned char full[32];
  unsigned int len = 0;
  ASSERT_NE(
      HMAC(EVP_sha256(), key.data(), static_cast<int>(key.size()), f.data(), kHeaderSize + payload.size(), full, &len),
      nullptr);
  ASSERT_EQ(len, 32u);
  const std::size_t tag_at = kHeaderSize + payload.size() + kCrcSize;
  EXPECT_EQ(std::vector<std::uint8_t>(f.begin() + tag_at, f.end()), std::vector<std::uint8_t>(full, full + kTagSize));
  // The CRC still covers header + payload only.
  const std::uint32_t crc = crc32(std::span<const std::uint8_t>(f.data(), kHeaderSize + payload.size()));
  EXPECT_EQ(f[kHeaderSize + payload.size()], crc & 0xFF);

  Decoder d = make_decoder(key);
  auto r = d.next();
  EXPECT_FALSE(r.has_value());
  ASSERT_EQ(d.feed(f), f.size());
  r = d.next();
  ASSERT_TRUE(r && r->ok());
  EXPECT_TRUE(r->value().authenticated);
  EXPECT_EQ(r->value().payload, payload);
}

TEST(RuleF11, UnsignedFrameIsRejectedAsUnauthenticatedWhenAKeyIsConfigured) {
  Encoder plain = make_encoder();
  Decoder d = make_decoder(test_key());
  ASSERT_GT(d.feed(plain.encode(MessageType::kTask, bytes("{}"))), 0u);
  auto r = d.next();
  ASSERT_TRUE(r.has_value());
  ASSERT_FALSE(r->ok());
  EXPECT_EQ(r->error().code, ErrorCode::kBadAuth);
  EXPECT_NE(r->error().message.find("unauthenticated"), std::string::npos);
}

TEST(RuleF12, BadTagWrongKeyOrAlteredSignedFrameIsBadAuth) {
  const auto key = test_key();
  Encoder e = make_encoder(key);
  Encoder other = make_encoder(test_key(1));
  const auto good = e.encode(MessageType::kHeartbeat, heartbeat_payload());

  auto flipped_tag = good;
  flipped_tag.back() ^= 0x01;
  auto altered = good;  // payload changed and CRC recomputed: only the tag can catch it
  altered[kHeaderSize] = '[';
  fix_crc(altered);
  auto wrong_key = other.encode(MessageType::kHeartbeat, heartbeat_payload());

  for (auto* f : {&flipped_tag, &altered, &wrong_key}) {
    Decoder d = make_decoder(key);
    EXPECT_EQ(decode_all(d, *f), std::vector<std::string>{"err bad_auth"});
    EXPECT_EQ(d.stats().errors(ErrorCode::kBadAuth), 1u);
  }
}

TEST(RuleF13, ReplayedFrameIsRejected) {
  const auto key = test_key();
  Encoder e = make_encoder(key);
  const auto f = e.encode(MessageType::kHeartbeat, heartbeat_payload());
  auto stream = f;
  append(stream, f);
  Decoder d = make_decoder(key);
  const auto out = decode_all(d, stream);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[0].substr(0, 12), "ok heartbeat");
  EXPECT_EQ(out[1], "err replay");
  EXPECT_EQ(d.stats().errors(ErrorCode::kReplay), 1u);
}

TEST(RuleF13, OrderIsTimestampThenSequencePerLink) {
  const auto key = test_key();
  ManualClock clock;
  Encoder a = make_encoder(key, 1, clock.fn(), 10);
  Encoder a_old = make_encoder(key, 1, clock.fn(), 5);  // same link, lower sequence
  Encoder b = make_encoder(key, 2, clock.fn(), 0);      // other link: its own window
  *clock.now = 1000;
  std::vector<std::uint8_t> stream = a.encode(MessageType::kHeartbeat, {});  // (1000, 10) ok
  append(stream, a_old.encode(MessageType::kHeartbeat, {}));                 // (1000, 5)  replay
  append(stream, b.encode(MessageType::kHeartbeat, {}));                     // link 2 ok
  *clock.now = 1001;
  append(stream, a_old.encode(MessageType::kHeartbeat, {}));  // (1001, 6)  ok: newer ts
  *clock.now = 999;
  append(stream, a.encode(MessageType::kHeartbeat, {}));  // encoder clamps ts to 1000 -> (1000, 11) < (1001, 6): replay
  Decoder d = make_decoder(key);
  std::vector<std::string> codes;
  for (const auto& s : decode_all(d, stream)) codes.push_back(s.substr(0, 6));
  EXPECT_EQ(codes, (std::vector<std::string>{"ok hea", "err re", "ok hea", "ok hea", "err re"}));
}

TEST(RuleF13, SequenceWrapAtEqualTimestampIsNewer) {
  ReplayWindow w;
  ASSERT_TRUE(w.check_and_update(0, 100, 0xFFFFFFFFu).ok());
  EXPECT_TRUE(w.check_and_update(0, 100, 0u).ok());
  EXPECT_FALSE(w.check(0, 100, 0xFFFFFFFFu).ok());
  EXPECT_FALSE(w.check(0, 99, 5u).ok());
  EXPECT_TRUE(w.check(1, 1, 1).ok());
}

TEST(RuleF13, FramesFailingTheTagDoNotMoveTheWindow) {
  const auto key = test_key();
  ManualClock clock;
  Encoder forger = make_encoder(test_key(9), 0, clock.fn());
  Encoder e = make_encoder(key, 0, clock.fn());
  *clock.now = 1'000'000'000;
  auto stream = forger.encode(MessageType::kHeartbeat, {});  // far-future timestamp, wrong key
  *clock.now = 5;
  append(stream, e.encode(MessageType::kHeartbeat, {}));
  Decoder d = make_decoder(key);
  const auto out = decode_all(d, stream);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[0], "err bad_auth");
  EXPECT_EQ(out[1].substr(0, 12), "ok heartbeat");
}

TEST(RuleF13, ASharedWindowRejectsReplayAcrossConnections) {
  const auto key = test_key();
  Encoder e = make_encoder(key);
  const auto f = e.encode(MessageType::kTask, bytes("{}"));
  auto window = std::make_shared<ReplayWindow>();
  Decoder first = make_decoder(key, kDefaultMaxPayload, window);
  EXPECT_EQ(decode_all(first, f).at(0).substr(0, 7), "ok task");
  Decoder reconnect = make_decoder(key, kDefaultMaxPayload, window);
  EXPECT_EQ(decode_all(reconnect, f), std::vector<std::string>{"err replay"});
  Decoder fresh = make_decoder(key);  // without sharing, each Decoder has its own window
  EXPECT_EQ(decode_all(fresh, f).at(0).substr(0, 7), "ok task");
}

TEST(RuleF14, WithoutAKeySignedFramesAreAcceptedUnauthenticated) {
  Encoder e = make_encoder(test_key());
  Decoder d = make_decoder();
  const auto out = decode_all(d, e.encode(MessageType::kHeartbeat, heartbeat_payload()));
  ASSERT_EQ(out.size(), 1u);
  EXPECT_NE(out[0].find("auth=0"), std::string::npos);
}

TEST(RuleF15, KeysShorterThanSixteenBytesAreRefused) {
  EncoderConfig ec;
  ec.psk = std::vector<std::uint8_t>(15, 1);
  auto e = Encoder::create(ec);
  ASSERT_FALSE(e.ok());
  EXPECT_EQ(e.error().describe(), "invalid_argument: psk: must be at least 16 bytes, got 15");
  DecoderConfig dc;
  dc.psk = std::vector<std::uint8_t>(15, 1);
  EXPECT_FALSE(Decoder::create(dc).ok());
  dc.psk = std::vector<std::uint8_t>(16, 1);
  EXPECT_TRUE(Decoder::create(dc).ok());

  auto k = parse_psk_hex("000102030405060708090a0b0c0d0e0F\n");
  ASSERT_TRUE(k.ok());
  EXPECT_EQ(k->size(), 16u);
  EXPECT_EQ((*k)[15], 0x0F);
  EXPECT_FALSE(parse_psk_hex("0001").ok());
  EXPECT_FALSE(parse_psk_hex("zz0102030405060708090a0b0c0d0e0f").ok());
  EXPECT_FALSE(parse_psk_hex("000").ok());
}

// ---- F16: ChaCha20-Poly1305 tags --------------------------------------------------------

Encoder make_poly_encoder(std::vector<std::uint8_t> key, std::function<std::uint64_t()> clock = nullptr,
                          std::uint32_t first_seq = 0, std::uint8_t link = 0) {
  EncoderConfig c;
  c.psk = std::move(key);
  c.link_id = link;
  c.first_sequence = first_seq;
  c.clock_us = clock ? std::move(clock) : [] { return std::uint64_t{1'000'000}; };
  c.tag = TagAlgorithm::kChaCha20Poly1305;
  auto e = Encoder::create(std::move(c));
  EXPECT_TRUE(e.ok()) << e.error().describe();
  return std::move(e.value());
}

Decoder make_poly_decoder(std::vector<std::uint8_t> key) {
  DecoderConfig c;
  c.psk = std::move(key);
  c.tag = TagAlgorithm::kChaCha20Poly1305;
  auto d = Decoder::create(std::move(c));
  EXPECT_TRUE(d.ok()) << d.error().describe();
  return std::move(d.value());
}

// RFC 8439 section 2.8 built from its parts with OpenSSL's raw primitives, independently of the
// AEAD the code uses: one-time key = ChaCha20(key, counter 0, nonce)[0..32), then
// Poly1305(otk, aad || pad16 || le64(aad_len) || le64(0)) for an empty ciphertext.
std::vector<std::uint8_t> rfc8439_tag(const std::vector<std::uint8_t>& key, const std::uint8_t (&nonce)[12],
                                      std::span<const std::uint8_t> aad) {
  std::uint8_t iv[16] = {0, 0, 0, 0};  // OpenSSL's ChaCha20 IV: 32-bit block counter, then the nonce
  std::memcpy(iv + 4, nonce, 12);
  std::uint8_t zeros[32] = {};
  std::uint8_t otk[32];
  int n = 0;
  EVP_CIPHER_CTX* c = EVP_CIPHER_CTX_new();
  EXPECT_EQ(EVP_EncryptInit_ex(c, EVP_chacha20(), nullptr, key.data(), iv), 1);
  EXPECT_EQ(EVP_EncryptUpdate(c, otk, &n, zeros, 32), 1);
  EVP_CIPHER_CTX_free(c);

  std::vector<std::uint8_t> mac_data(aad.begin(), aad.end());
  mac_data.resize((mac_data.size() + 15) / 16 * 16, 0);
  for (int i = 0; i < 8; ++i) mac_data.push_back(static_cast<std::uint8_t>(std::uint64_t{aad.size()} >> (8 * i)));
  for (int i = 0; i < 8; ++i) mac_data.push_back(0);
  EVP_MAC* mac = EVP_MAC_fetch(nullptr, "POLY1305", nullptr);
  EVP_MAC_CTX* m = EVP_MAC_CTX_new(mac);
  std::vector<std::uint8_t> tag(16);
  std::size_t len = 0;
  EXPECT_EQ(EVP_MAC_init(m, otk, sizeof otk, nullptr), 1);
  EXPECT_EQ(EVP_MAC_update(m, mac_data.data(), mac_data.size()), 1);
  EXPECT_EQ(EVP_MAC_final(m, tag.data(), &len, tag.size()), 1);
  EXPECT_EQ(len, 16u);
  EVP_MAC_CTX_free(m);
  EVP_MAC_free(mac);
  return tag;
}

TEST(RuleF16, Poly1305FramesCarryTheRfc8439TagOverHeaderAndPayloadWithTimestampSequenceNonce) {
  const auto key = test_key(3);
  ManualClock clock;
  *clock.now = 0x0102030405060708;
  Encoder e = make_poly_encoder(key, clock.fn(), 0xA0B0C0D0u);
  EXPECT_TRUE(e.signing());
  EXPECT_EQ(e.tag_algorithm(), TagAlgorithm::kChaCha20Poly1305);
  const auto payload = heartbeat_payload();
  for (int frame = 0; frame < 3; ++frame) {  // a context reused frame after frame keeps giving the right tag
    const auto f = e.encode(MessageType::kHeartbeat, payload);
    ASSERT_EQ(f.size(), frame_size(payload.size(), true));
    EXPECT_EQ(f[kOffFlags], kFlagSigned | kFlagPoly1305);
    const FrameHeader h = read_header(f.data());
    std::uint8_t nonce[12];
    for (int i = 0; i < 8; ++i) nonce[i] = static_cast<std::uint8_t>(h.timestamp_us >> (8 * i));
    for (int i = 0; i < 4; ++i) nonce[8 + i] = static_cast<std::uint8_t>(h.sequence >> (8 * i));
    EXPECT_EQ(h.sequence, 0xA0B0C0D0u + static_cast<std::uint32_t>(frame));
    const std::size_t tag_at = kHeaderSize + payload.size() + kCrcSize;
    EXPECT_EQ(std::vector<std::uint8_t>(f.begin() + tag_at, f.end()),
              rfc8439_tag(key, nonce, std::span<const std::uint8_t>(f.data(), kHeaderSize + payload.size())))
        << "frame " << frame;
    // The CRC is unchanged by the tag algorithm (F09).
    const std::uint32_t crc = crc32(std::span<const std::uint8_t>(f.data(), kHeaderSize + payload.size()));
    EXPECT_EQ(f[kHeaderSize + payload.size()], crc & 0xFF);
  }
}

TEST(RuleF16, Poly1305FramesVerifyAndEveryAlteredByteOrWrongKeyIsBadAuth) {
  const auto key = test_key(3);
  Encoder e = make_poly_encoder(key);
  const auto good = e.encode(MessageType::kTask, bytes(R"({"x":1})"));
  {
    Decoder d = make_poly_decoder(key);
    const auto out = decode_all(d, good);
    ASSERT_EQ(out.size(), 1u);
    EXPECT_NE(out[0].find("auth=1"), std::string::npos) << out[0];
  }
  // Every byte under the tag (header, payload) and every tag byte: the CRC is fixed up so only
  // the tag can catch it. Magic, version, flags and length fail earlier checks instead.
  const std::size_t covered = kHeaderSize + 7;
  for (std::size_t i = 0; i < good.size(); ++i) {
    const bool length = i >= kOffLength && i < kHeaderSize;
    if (i < kOffType || i == kOffFlags || length || (i >= covered && i < covered + kCrcSize)) continue;
    auto bad = good;
    bad[i] ^= 0x20;
    if (i < covered) fix_crc(bad);
    if (i == kOffType && !is_known_message_type(bad[i])) continue;
    Decoder d = make_poly_decoder(key);
    EXPECT_EQ(decode_all(d, bad), std::vector<std::string>{"err bad_auth"}) << "byte " << i;
  }
  Decoder wrong = make_poly_decoder(test_key(4));
  EXPECT_EQ(decode_all(wrong, good), std::vector<std::string>{"err bad_auth"});
}

TEST(RuleF16, AReceiverAcceptsOnlyItsConfiguredAlgorithmUnderAKey) {
  const auto key = test_key(3);
  Encoder hmac = make_encoder(key);
  Encoder poly = make_poly_encoder(key);
  Decoder expects_poly = make_poly_decoder(key);
  const auto hmac_frame = hmac.encode(MessageType::kHeartbeat, heartbeat_payload());
  EXPECT_EQ(decode_all(expects_poly, hmac_frame), std::vector<std::string>{"err bad_auth"});
  Decoder expects_hmac = make_decoder(key);
  const auto poly_frame = poly.encode(MessageType::kHeartbeat, heartbeat_payload());
  expects_hmac.feed(poly_frame);
  auto got = expects_hmac.next();
  ASSERT_TRUE(got && !got->ok());
  EXPECT_EQ(got->error().code, ErrorCode::kBadAuth);
  EXPECT_EQ(got->error().message, "tag: frame 0 is tagged with chacha20-poly1305, this link expects hmac-sha256");
  // Without a key, either is accepted unauthenticated (F14).
  Decoder open = make_decoder();
  auto out = decode_all(open, poly_frame);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_NE(out[0].find("auth=0"), std::string::npos);
  // An unsigned frame is still refused (F11).
  Encoder plain = make_encoder();
  Decoder strict = make_poly_decoder(key);
  EXPECT_EQ(decode_all(strict, plain.encode(MessageType::kHeartbeat, {})), std::vector<std::string>{"err bad_auth"});
}

TEST(RuleF16, ThePoly1305BitWithoutTheSignedBitIsUnsupported) {
  Encoder e = make_encoder();
  auto f = e.encode(MessageType::kHeartbeat, heartbeat_payload());
  f[kOffFlags] = kFlagPoly1305;
  fix_crc(f);
  Decoder d = make_decoder();
  d.feed(f);
  auto r = d.next();
  ASSERT_TRUE(r && !r->ok());
  EXPECT_EQ(r->error().code, ErrorCode::kUnsupported);
  EXPECT_EQ(r->error().message, "flags: the poly1305 bit without the signed bit (0x02)");
}

TEST(RuleF16, TimestampsStrictlyIncreaseSoNoNonceRepeatsEvenWhenTheClockStallsOrStepsBack) {
  ManualClock clock;
  *clock.now = 5000;
  Encoder e = make_poly_encoder(test_key(3), clock.fn(), 0xFFFFFFFEu);
  std::vector<std::uint64_t> ts;
  ts.reserve(5);
  for (int i = 0; i < 3; ++i) ts.push_back(read_header(e.encode(MessageType::kHeartbeat, {}).data()).timestamp_us);
  *clock.now = 10;  // stepped back
  ts.push_back(read_header(e.encode(MessageType::kHeartbeat, {}).data()).timestamp_us);
  *clock.now = 9000;
  ts.push_back(read_header(e.encode(MessageType::kHeartbeat, {}).data()).timestamp_us);
  EXPECT_EQ(ts, (std::vector<std::uint64_t>{5000, 5001, 5002, 5003, 9000}));
  // HMAC tags keep F07's non-decreasing timestamps (nothing there depends on a unique nonce).
  Encoder h = make_encoder(test_key(3), 0, clock.fn());
  EXPECT_EQ(read_header(h.encode(MessageType::kHeartbeat, {}).data()).timestamp_us, 9000u);
  EXPECT_EQ(read_header(h.encode(MessageType::kHeartbeat, {}).data()).timestamp_us, 9000u);
}

TEST(RuleF16, ReplayRejectionIsTheSameAsForHmacTags) {
  const auto key = test_key(3);
  Encoder e = make_poly_encoder(key);
  const auto f = e.encode(MessageType::kHeartbeat, heartbeat_payload());
  auto stream = f;
  append(stream, f);
  Decoder d = make_poly_decoder(key);
  const auto out = decode_all(d, stream);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[0].substr(0, 12), "ok heartbeat");
  EXPECT_EQ(out[1], "err replay");
}

TEST(RuleF16, APoly1305KeyMustBeExactlyThirtyTwoBytes) {
  for (std::size_t n : {16u, 31u, 33u, 64u}) {
    EncoderConfig ec;
    ec.psk = std::vector<std::uint8_t>(n, 1);
    ec.tag = TagAlgorithm::kChaCha20Poly1305;
    auto e = Encoder::create(ec);
    ASSERT_FALSE(e.ok()) << n;
    EXPECT_EQ(e.error().describe(),
              "invalid_argument: psk: a ChaCha20-Poly1305 key must be exactly 32 bytes, got " + std::to_string(n));
    DecoderConfig dc;
    dc.psk = ec.psk;
    dc.tag = TagAlgorithm::kChaCha20Poly1305;
    EXPECT_FALSE(Decoder::create(dc).ok()) << n;
  }
  EncoderConfig bad;
  bad.psk = test_key();
  bad.tag = static_cast<TagAlgorithm>(7);
  auto e = Encoder::create(bad);
  ASSERT_FALSE(e.ok());
  EXPECT_EQ(e.error().describe(), "invalid_argument: tag: unknown algorithm 7");
}

// ---- D01-D06: streaming decoder ---------------------------------------------------------

std::vector<std::uint8_t> sample_stream(Encoder& e) {
  std::vector<std::uint8_t> s;
  append(s, e.encode(MessageType::kHello, bytes(R"({"a":1})")));
  std::vector<std::uint8_t> big(5000);
  for (std::size_t i = 0; i < big.size(); ++i) big[i] = static_cast<std::uint8_t>(i * 31);
  big[100] = 'G';  // a magic inside a payload must not confuse the decoder
  big[101] = 'R';
  big[102] = 'S';
  big[103] = 'P';
  append(s, e.encode(MessageType::kFrame, big));
  append(s, e.encode(MessageType::kHeartbeat, {}));
  append(s, e.encode(MessageType::kDetections, bytes(R"({"detections":[]})")));
  return s;
}

TEST(RuleD01, AnySplitGivesTheSameMessages) {
  for (bool sign : {false, true}) {
    const auto key = sign ? test_key() : std::vector<std::uint8_t>{};
    Encoder e = make_encoder(key);
    const auto stream = sample_stream(e);
    Decoder ref = make_decoder(key);
    const auto expected = decode_all(ref, stream);
    ASSERT_EQ(expected.size(), 4u);
    for (const auto& s : expected) EXPECT_EQ(s.substr(0, 2), "ok");
    for (std::size_t cut = 0; cut <= stream.size(); ++cut) {
      Decoder d = make_decoder(key);
      std::vector<std::string> got;
      for (auto [from, to] : {std::pair{std::size_t{0}, cut}, std::pair{cut, stream.size()}}) {
        ASSERT_EQ(d.feed(stream.data() + from, to - from), to - from);
        while (auto r = d.next()) got.push_back(summarize(*r));
      }
      ASSERT_EQ(got, expected) << "split at byte " << cut << (sign ? " (signed)" : "");
    }
  }
}

TEST(RuleD01, ByteAtATimeAndRandomChunksGiveTheSameMessages) {
  Encoder e = make_encoder();
  const auto stream = sample_stream(e);
  Decoder ref = make_decoder();
  const auto expected = decode_all(ref, stream);
  Decoder one = make_decoder();
  EXPECT_EQ(decode_chunked(one, stream, {1}), expected);
  std::mt19937 rng(42);
  for (int trial = 0; trial < 20; ++trial) {
    std::vector<std::size_t> chunks;
    chunks.reserve(16);
    for (int i = 0; i < 16; ++i) chunks.push_back(1 + rng() % 700);
    Decoder d = make_decoder();
    EXPECT_EQ(decode_chunked(d, stream, chunks), expected) << "trial " << trial;
  }
}

TEST(RuleD02, GarbageBeforeAndInsideTheStreamIsSkippedWithOneErrorPerRun) {
  Encoder e = make_encoder();
  const auto a = e.encode(MessageType::kHeartbeat, heartbeat_payload());
  const auto b = e.encode(MessageType::kTelemetry, bytes(R"({"x":1})"));
  const auto c = e.encode(MessageType::kHeartbeat, {});
  std::vector<std::uint8_t> stream = bytes("garbage! GRS GR G");  // partial magics in garbage
  append(stream, a);
  append(stream, bytes(std::string_view("\x00\x01\x02GRSX more noise", 18)));
  append(stream, b);
  append(stream, std::vector<std::uint8_t>(a.begin(), a.begin() + 10));  // a torn frame...
  append(stream, c);                                                     // ...then a whole one
  append(stream, bytes("trailing"));

  Decoder ref = make_decoder();
  const auto expected = decode_all(ref, stream);
  std::vector<std::string> kinds;
  kinds.reserve(expected.size());
  for (const auto& s : expected) kinds.push_back(s.substr(0, s.find(' ', 4)));
  EXPECT_EQ(kinds, (std::vector<std::string>{"err bad_magic", "ok heartbeat", "err bad_magic", "ok telemetry",
                                             // the torn header reads its length from the next frame's bytes
                                             "err too_large", "ok heartbeat", "err bad_magic"}));
  for (std::size_t cut = 0; cut <= stream.size(); ++cut) {
    Decoder d = make_decoder();
    std::vector<std::string> got;
    d.feed(stream.data(), cut);
    while (auto r = d.next()) got.push_back(summarize(*r));
    d.feed(stream.data() + cut, stream.size() - cut);
    while (auto r = d.next()) got.push_back(summarize(*r));
    ASSERT_EQ(got, expected) << "split at byte " << cut;
  }
  Decoder one = make_decoder();
  EXPECT_EQ(decode_chunked(one, stream, {1}), expected);
  EXPECT_EQ(ref.stats().errors(ErrorCode::kBadMagic), 3u);
  EXPECT_EQ(ref.stats().messages, 3u);
  EXPECT_GT(ref.stats().bytes_discarded, 0u);
}

TEST(RuleD03, ATruncatedFrameYieldsNothingUntilItCompletes) {
  Encoder e = make_encoder();
  const auto f = e.encode(MessageType::kHeartbeat, heartbeat_payload());
  for (std::size_t keep : {std::size_t{2}, std::size_t{10}, kHeaderSize, f.size() - 1}) {
    Decoder d = make_decoder();
    ASSERT_EQ(d.feed(f.data(), keep), keep);
    EXPECT_FALSE(d.next().has_value()) << keep;
    EXPECT_EQ(d.buffered(), keep);
    EXPECT_EQ(d.stats().total_errors(), 0u);
    d.feed(f.data() + keep, f.size() - keep);
    auto r = d.next();
    ASSERT_TRUE(r && r->ok()) << keep;
    EXPECT_EQ(d.buffered(), 0u);
  }
}

TEST(RuleD04, TheBufferIsBoundedEvenWhenTheCallerDoesNotDrain) {
  Decoder d = make_decoder({}, 1024);
  EXPECT_EQ(d.buffer_limit(), frame_size(1024, true) + std::size_t{64} * 1024);
  std::vector<std::uint8_t> noise(1 << 20, 'x');
  const std::size_t took = d.feed(noise);
  EXPECT_EQ(took, d.buffer_limit());
  EXPECT_EQ(d.feed(noise), 0u);  // full until drained
  while (d.next()) {
  }
  EXPECT_EQ(d.feed(noise), d.buffer_limit());
  EXPECT_LE(d.buffer_capacity(), 2 * d.buffer_limit());
}

TEST(RuleD04, StreamingGarbageInChunksKeepsCapacitySmall) {
  Decoder d = make_decoder();
  std::vector<std::uint8_t> chunk(std::size_t{64} * 1024);
  for (std::size_t i = 0; i < chunk.size(); ++i) chunk[i] = static_cast<std::uint8_t>(i * 13 + 1);
  for (int i = 0; i < 160; ++i) {  // 10 MiB of noise
    ASSERT_EQ(d.feed(chunk), chunk.size());
    while (d.next()) {
    }
  }
  EXPECT_LE(d.buffer_capacity(), 256u * 1024u);
  EXPECT_EQ(d.stats().errors(ErrorCode::kBadMagic), 1u);
}

TEST(RuleD05, ErrorsAreValuesWithCodeAndMessageCountedByKind) {
  Encoder e = make_encoder();
  auto bad_crc = e.encode(MessageType::kHeartbeat, {});
  bad_crc.back() ^= 1;
  std::vector<std::uint8_t> stream = bytes("junk");
  append(stream, bad_crc);
  append(stream, e.encode(static_cast<MessageType>(99), {}));
  Decoder d = make_decoder();
  std::vector<Error> errors;
  d.feed(stream);
  while (auto r = d.next()) {
    ASSERT_FALSE(r->ok());
    errors.push_back(r->error());
  }
  ASSERT_EQ(errors.size(), 3u);
  for (const auto& err : errors) EXPECT_FALSE(err.message.empty());
  EXPECT_EQ(errors[2].describe(), "unknown_type: type: unknown message type 99");
  EXPECT_EQ(d.stats().errors(ErrorCode::kBadMagic), 1u);
  EXPECT_EQ(d.stats().errors(ErrorCode::kBadCrc), 1u);
  EXPECT_EQ(d.stats().errors(ErrorCode::kUnknownType), 1u);
  EXPECT_EQ(d.stats().total_errors(), 3u);
}

TEST(RuleD06, ChecksumFailuresRescanButRejectedValidFramesAreSkippedWhole) {
  // A payload that itself contains a complete valid frame.
  Encoder inner_enc = make_encoder();
  const auto inner = inner_enc.encode(MessageType::kHeartbeat, heartbeat_payload());
  Encoder e = make_encoder();

  auto corrupt = e.encode(MessageType::kFrame, inner);
  corrupt.back() ^= 0xFF;  // bad CRC: one byte is skipped, so the inner frame is found
  Decoder d1 = make_decoder();
  auto out = decode_all(d1, corrupt);
  ASSERT_EQ(out.size(), 3u);
  EXPECT_EQ(out[0], "err bad_crc");
  EXPECT_EQ(out[1].substr(0, 12), "ok heartbeat");
  EXPECT_EQ(out[2], "err bad_magic");  // the outer frame's CRC bytes are garbage after the inner frame

  auto unknown = e.encode(static_cast<MessageType>(42), inner);  // CRC fine: skipped whole
  Decoder d2 = make_decoder();
  EXPECT_EQ(decode_all(d2, unknown), std::vector<std::string>{"err unknown_type"});
}

// ---- API: zero-copy decode, allocation-free encode ------------------------------------

TEST(FrameApi, NextViewPointsIntoTheBuffer) {
  Encoder e = make_encoder();
  Decoder d = make_decoder();
  d.feed(e.encode(MessageType::kHeartbeat, heartbeat_payload()));
  auto v = d.next_view();
  ASSERT_TRUE(v && v->ok());
  EXPECT_EQ(std::string(v->value().payload.begin(), v->value().payload.end()), R"({"uptime_us":5})");
  EXPECT_EQ(v->value().header.type, MessageType::kHeartbeat);
}

TEST(FrameApi, EncodeIntoReusesTheCallersBuffer) {
  Encoder e = make_encoder(test_key());
  std::vector<std::uint8_t> out;
  out.reserve(4096);
  const auto* data = out.data();
  const std::vector<std::uint8_t> payload(1000, 7);
  ASSERT_TRUE(e.encode_into(MessageType::kFrame, payload, out).ok());
  EXPECT_EQ(out.size(), frame_size(1000, true));
  ASSERT_TRUE(e.encode_into(MessageType::kFrame, payload, out).ok());
  EXPECT_EQ(out.data(), data);  // no reallocation

  std::array<std::uint8_t, 64> small{};
  const std::span<const std::uint8_t> parts[1] = {payload};
  auto r = e.encode_into(MessageType::kFrame, std::span<const std::span<const std::uint8_t>>(parts),
                         std::span<std::uint8_t>(small));
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().code, ErrorCode::kInvalidArgument);
  EXPECT_EQ(e.next_sequence(), 2u);  // a failed encode does not consume a sequence number
}

TEST(FrameApi, MessageTypeNames) {
  EXPECT_EQ(to_string(MessageType::kHelloAck), "hello_ack");
  EXPECT_EQ(to_string(static_cast<MessageType>(77)), "unknown");
}

}  // namespace
}  // namespace grasp::proto
