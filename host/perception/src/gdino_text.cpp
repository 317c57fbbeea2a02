#include "grasp/perception/gdino_text.hpp"

#include <algorithm>
#include <cmath>

#include "grasp/perception/detector.hpp"

namespace grasp::perception {
namespace {

std::string_view trim(std::string_view s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string_view::npos) return {};
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

}  // namespace

std::string make_caption(std::span<const std::string> queries) {
  std::string c;
  for (const auto& q : queries) {
    if (!c.empty()) c += ' ';
    c += trim(q);
    c += " .";
  }
  return c;
}

Status encode_caption_into(const WordPieceTokenizer& tok, std::span<const std::string> queries,
                           const CaptionOptions& options, EncodedCaption& out) {
  if (queries.empty()) return make_error(ErrorCode::kInvalidArgument, "caption: no queries");
  out.input_ids.clear();
  out.phrases.clear();
  out.input_ids.push_back(tok.cls_id());
  for (std::size_t qi = 0; qi < queries.size(); ++qi) {
    const std::size_t begin = out.input_ids.size();
    tok.tokenize_into(trim(queries[qi]), out.input_ids);
    // A query made only of punctuation would add "." or "?" pieces that the mask builder
    // reads as phrase ends, shifting every later phrase; refuse it instead.
    for (std::size_t t = begin; t < out.input_ids.size(); ++t) {
      const auto id = out.input_ids[t];
      if (id == tok.period_id() || id == tok.question_id() || id == tok.cls_id() || id == tok.sep_id())
        return make_error(ErrorCode::kInvalidArgument, "query " + std::to_string(qi) + " (\"" + queries[qi] +
                                                           "\"): contains '.', '?' or a special token");
    }
    if (out.input_ids.size() == begin)
      return make_error(ErrorCode::kInvalidArgument,
                        "query " + std::to_string(qi) + " (\"" + queries[qi] + "\"): tokenizes to nothing");
    out.phrases.push_back({qi, begin, out.input_ids.size()});
    out.input_ids.push_back(tok.period_id());
  }
  out.input_ids.push_back(tok.sep_id());
  const std::size_t real = out.input_ids.size();
  if (real > options.max_length)
    return make_error(ErrorCode::kInvalidArgument, "caption \"" + make_caption(queries) + "\" needs " +
                                                       std::to_string(real) + " tokens; the model takes at most " +
                                                       std::to_string(options.max_length));
  if (options.pad_to > 0 && real > options.pad_to)
    return make_error(ErrorCode::kInvalidArgument, "caption needs " + std::to_string(real) +
                                                       " tokens but the model's fixed text length is " +
                                                       std::to_string(options.pad_to));
  const std::size_t L = options.pad_to > 0 ? options.pad_to : real;
  out.length = L;
  out.real_tokens = real;
  out.input_ids.resize(L, tok.pad_id());
  out.attention_mask.assign(L, 0);
  std::fill_n(out.attention_mask.begin(), real, 1);
  out.token_type_ids.assign(L, 0);
  out.position_ids.assign(L, 0);
  out.text_token_mask.assign(L * L, 0);
  out.phrase_of_token.assign(L, -1);
  for (std::size_t i = 0; i < L; ++i) out.text_token_mask[i * L + i] = 1;
  for (std::size_t p = 0; p < out.phrases.size(); ++p) {
    const auto& ph = out.phrases[p];
    const std::size_t b = ph.begin;
    const std::size_t e = ph.end + 1;  // include the closing "."
    for (std::size_t r = b; r < e; ++r) {
      out.position_ids[r] = static_cast<std::int64_t>(r - b);
      std::fill_n(out.text_token_mask.begin() + static_cast<std::ptrdiff_t>(r * L + b), e - b, 1);
    }
    for (std::size_t t = ph.begin; t < ph.end; ++t) out.phrase_of_token[t] = static_cast<std::int32_t>(p);
  }
  return {};
}

Result<EncodedCaption> encode_caption(const WordPieceTokenizer& tok, std::span<const std::string> queries,
                                      const CaptionOptions& options) {
  EncodedCaption c;
  if (auto st = encode_caption_into(tok, queries, options, c); !st) return st.error();
  return c;
}

std::vector<Detection> postprocess(std::span<const float> logits, std::size_t logit_stride,
                                   std::span<const float> boxes, std::size_t num_queries, const EncodedCaption& caption,
                                   std::span<const std::string> queries, const PostprocessOptions& options) {
  std::vector<Detection> out;
  const std::size_t L = std::min(caption.real_tokens, logit_stride);
  if (logits.size() < num_queries * logit_stride || boxes.size() < num_queries * 4) return out;
  // Thresholds compare in logit space: sigmoid is monotonic, so only kept slots pay for exp().
  auto to_logit = [](double p) { return static_cast<float>(std::log(p / (1.0 - p))); };
  const float box_raw = to_logit(std::clamp(options.box_threshold, 1e-6, 1.0 - 1e-6));
  const float text_raw = to_logit(std::clamp(options.text_threshold, 1e-6, 1.0 - 1e-6));
  for (std::size_t q = 0; q < num_queries; ++q) {
    const float* row = logits.data() + q * logit_stride;
    float best = -INFINITY;
    for (std::size_t t = 0; t < L; ++t) best = std::max(best, row[t]);
    if (!(best > box_raw)) continue;
    std::int32_t phrase = -1;
    float phrase_best = -INFINITY;
    for (std::size_t t = 0; t < L; ++t) {
      const std::int32_t p = caption.phrase_of_token[t];
      if (p < 0 || !(row[t] > text_raw)) continue;
      if (row[t] > phrase_best) {
        phrase_best = row[t];
        phrase = p;
      }
    }
    if (phrase < 0) continue;
    const std::size_t qi = caption.phrases[static_cast<std::size_t>(phrase)].query_index;
    if (qi >= queries.size()) continue;
    const float* b = boxes.data() + q * 4;
    Detection d;
    d.label = queries[qi];
    d.box = Box{b[0], b[1], std::max(0.0F, b[2]), std::max(0.0F, b[3])};
    d.logit = 1.0 / (1.0 + std::exp(-static_cast<double>(best)));
    if (!std::isfinite(d.box.cx) || !std::isfinite(d.box.cy) || !std::isfinite(d.box.w) || !std::isfinite(d.box.h))
      continue;
    out.push_back(std::move(d));
  }
  // Query order, as upstream predict() returns them: the selector ranks, not the detector.
  if (options.nms_iou > 0) out = nms_per_label(std::move(out), options.nms_iou);
  keep_highest(out, options.max_detections);
  return out;
}

}  // namespace grasp::perception
