// Fast Detections JSON codec; the contract is in grasp/proto/detail/detections_json.hpp.
#include "grasp/proto/detail/detections_json.hpp"

#include <array>
#include <charconv>
#include <cmath>
#include <limits>
#include <string>

#include <nlohmann/json.hpp>

namespace grasp::proto::detail {

namespace {

using json = nlohmann::json;

// ---- encode ---------------------------------------------------------------------------------

void put(std::string& out, std::string_view s) { out.append(s); }

void put_unsigned(std::string& out, std::uint64_t v) {
  char buf[24];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, r.ptr);
}

// nlohmann's own double formatting (Grisu2, "%.17g"-like layout, "1.0" for integral values), or
// null for a non-finite value, exactly as json::dump writes a number_float.
void put_double(std::string& out, double v) {
  if (!std::isfinite(v)) {
    out.append("null");
    return;
  }
  std::array<char, 64> buf{};
  char* end = nlohmann::detail::to_chars(buf.data(), buf.data() + buf.size(), v);
  out.append(buf.data(), end);
}

// Printable ASCII without quote or backslash is written as is; anything else (escapes, UTF-8,
// invalid bytes to be replaced) goes through nlohmann's serializer, as the DOM dump would.
void put_string(std::string& out, const std::string& s) {
  bool plain = true;
  for (unsigned char c : s) {
    if (c < 0x20 || c > 0x7E || c == '"' || c == '\\') {
      plain = false;
      break;
    }
  }
  if (plain) {
    out.push_back('"');
    out.append(s);
    out.push_back('"');
  } else {
    out.append(json(s).dump(-1, ' ', false, json::error_handler_t::replace));
  }
}

// ---- parse ----------------------------------------------------------------------------------

// SAX handler for exactly the Detections shape. Any event it does not expect returns false, which
// stops the parse: the caller then falls back to the DOM parser for the verdict and the message.
class DetectionsSax {
 public:
  explicit DetectionsSax(DetectionsMsg& out) : m_(out) {}

  bool complete() const { return done_; }

  bool null() { return false; }
  bool boolean(bool) { return false; }
  bool binary(json::binary_t&) { return false; }
  bool number_integer(json::number_integer_t v) { return number(static_cast<double>(v), false, 0); }
  bool number_unsigned(json::number_unsigned_t v) { return number(static_cast<double>(v), true, v); }
  bool number_float(json::number_float_t v, const json::string_t&) { return number(v, false, 0); }

  bool string(json::string_t& s) {
    if (at_ == At::kTopCamera) {
      if (s.empty() || s.size() > kMaxNameLength || !parse_camera_id(s, m_.camera)) return false;
      return value_done(At::kTop);
    }
    if (at_ == At::kDetLabel) {
      if (s.empty() || s.size() > kMaxLabelLength) return false;
      m_.detections.back().label = std::move(s);
      return value_done(At::kDet);
    }
    return false;
  }

  bool start_object(std::size_t) {
    switch (at_) {
      case At::kStart:
        at_ = At::kTop;
        return true;
      case At::kDetArray:
        if (m_.detections.size() >= kMaxDetections) return false;
        m_.detections.emplace_back();
        det_seen_ = 0;
        at_ = At::kDet;
        return true;
      case At::kTopTimings:
        at_ = At::kTimings;
        return true;
      default:
        return false;
    }
  }

  bool key(json::string_t& k) {
    if (at_ == At::kTop)
      return take_key(k, kTopKeys, top_seen_,
                      {At::kTopCamera, At::kTopDetections, At::kTopSequence, At::kTopSimilarity, At::kTopTimings});
    if (at_ == At::kDet) return take_key(k, kDetKeys, det_seen_, {At::kDetBox, At::kDetLabel, At::kDetLogit});
    if (at_ == At::kTimings)
      return take_key(k, kTimingKeys, timing_seen_, {At::kTiming, At::kTiming, At::kTiming, At::kTiming});
    return false;
  }

  bool end_object() {
    switch (at_) {
      case At::kTop:
        if (top_seen_ != 0b11111) return false;
        at_ = At::kEnd;
        done_ = true;
        return true;
      case At::kDet:
        if (det_seen_ != 0b111) return false;
        at_ = At::kDetArray;
        return true;
      case At::kTimings:
        if (timing_seen_ != 0b1111) return false;
        at_ = At::kTop;
        return true;
      default:
        return false;
    }
  }

  bool start_array(std::size_t) {
    if (at_ == At::kTopDetections) {
      at_ = At::kDetArray;
      return true;
    }
    if (at_ == At::kDetBox) {
      at_ = At::kBox;
      box_n_ = 0;
      return true;
    }
    return false;
  }

  bool end_array() {
    if (at_ == At::kDetArray) return value_done(At::kTop);
    if (at_ == At::kBox && box_n_ == 4) return value_done(At::kDet);
    return false;
  }

  bool parse_error(std::size_t, const std::string&, const nlohmann::detail::exception&) { return false; }

 private:
  enum class At {
    kStart,
    kTop,
    kTopCamera,
    kTopDetections,
    kTopSequence,
    kTopSimilarity,
    kTopTimings,
    kDetArray,
    kDet,
    kDetBox,
    kDetLabel,
    kDetLogit,
    kBox,
    kTimings,
    kTiming,
    kEnd,
  };
  // Keys in the order of their bit in the *_seen_ masks.
  static constexpr std::array<std::string_view, 5> kTopKeys{"camera", "detections", "frame_sequence", "goal_similarity",
                                                            "timings_us"};
  static constexpr std::array<std::string_view, 3> kDetKeys{"box", "label", "logit"};
  static constexpr std::array<std::string_view, 4> kTimingKeys{"decode", "inference", "receive", "send"};

  template <std::size_t N>
  bool take_key(const std::string& k, const std::array<std::string_view, N>& keys, unsigned& seen,
                std::array<At, N> next) {
    for (std::size_t i = 0; i < N; ++i) {
      if (k != keys[i]) continue;
      if (seen & (1u << i)) return false;  // repeated: the DOM keeps the last, let it decide
      seen |= 1u << i;
      key_ = i;
      at_ = next[i];
      return true;
    }
    return false;  // unknown key
  }

  bool value_done(At back) {
    at_ = back;
    return true;
  }

  static bool unit(double v) { return std::isfinite(v) && v >= 0.0 && v <= 1.0; }

  bool number(double d, bool is_unsigned, std::uint64_t u) {
    switch (at_) {
      case At::kTopSequence:
        if (!is_unsigned || u > std::numeric_limits<std::uint32_t>::max()) return false;
        m_.frame_sequence = static_cast<std::uint32_t>(u);
        return value_done(At::kTop);
      case At::kTopSimilarity:
        if (!unit(d)) return false;
        m_.goal_similarity = d;
        return value_done(At::kTop);
      case At::kDetLogit:
        if (!unit(d)) return false;
        m_.detections.back().logit = d;
        return value_done(At::kDet);
      case At::kBox: {
        if (box_n_ >= 4 || !unit(d)) return false;
        Box& b = m_.detections.back().box;
        double* fields[4] = {&b.cx, &b.cy, &b.w, &b.h};
        *fields[box_n_++] = d;
        return true;
      }
      case At::kTiming: {
        if (!is_unsigned) return false;
        HostTimings& t = m_.timings;
        std::uint64_t* fields[4] = {&t.decode_us, &t.inference_us, &t.receive_us, &t.send_us};
        *fields[key_] = u;
        return value_done(At::kTimings);
      }
      default:
        return false;
    }
  }

  DetectionsMsg& m_;
  At at_ = At::kStart;
  unsigned top_seen_ = 0, det_seen_ = 0, timing_seen_ = 0;
  std::size_t key_ = 0;
  int box_n_ = 0;
  bool done_ = false;
};

}  // namespace

std::vector<std::uint8_t> encode_detections_fast(const DetectionsMsg& m) {
  // The DOM dump's layout: keys in std::map (sorted) order, no spaces.
  std::string out;
  out.reserve(160 + 96 * m.detections.size());
  put(out, "{\"camera\":");
  put_string(out, std::string(to_string(m.camera)));
  put(out, ",\"detections\":[");
  for (std::size_t i = 0; i < m.detections.size(); ++i) {
    const Detection& d = m.detections[i];
    if (i > 0) out.push_back(',');
    put(out, "{\"box\":[");
    put_double(out, d.box.cx);
    out.push_back(',');
    put_double(out, d.box.cy);
    out.push_back(',');
    put_double(out, d.box.w);
    out.push_back(',');
    put_double(out, d.box.h);
    put(out, "],\"label\":");
    put_string(out, d.label);
    put(out, ",\"logit\":");
    put_double(out, d.logit);
    out.push_back('}');
  }
  put(out, "],\"frame_sequence\":");
  put_unsigned(out, m.frame_sequence);
  put(out, ",\"goal_similarity\":");
  put_double(out, m.goal_similarity);
  put(out, ",\"timings_us\":{\"decode\":");
  put_unsigned(out, m.timings.decode_us);
  put(out, ",\"inference\":");
  put_unsigned(out, m.timings.inference_us);
  put(out, ",\"receive\":");
  put_unsigned(out, m.timings.receive_us);
  put(out, ",\"send\":");
  put_unsigned(out, m.timings.send_us);
  put(out, "}}");
  return {out.begin(), out.end()};
}

bool parse_detections_fast(std::span<const std::uint8_t> payload, DetectionsMsg& out) {
  out = DetectionsMsg{};
  DetectionsSax sax(out);
  try {
    const bool ok = json::sax_parse(payload.begin(), payload.end(), &sax, json::input_format_t::json, /*strict=*/true);
    return ok && sax.complete();
  } catch (...) {
    return false;  // the DOM path reports it
  }
}

}  // namespace grasp::proto::detail
