#pragma once
// GroundingDINO text side and post-processing, free of libtorch so it is unit-tested and
// benchmarked without the model. The libtorch backend (gdino.hpp) only moves these buffers
// into tensors and back.
//
// Caption: "q1 . q2 . q3 ." (each query trimmed; lowercasing is the tokenizer's). Tokens:
//   [CLS] <q1 pieces> . <q2 pieces> . ... [SEP] [PAD]...
// Tensors, as GroundingDINO's generate_masks_with_special_tokens_and_transfer_map builds them
// (special tokens: [CLS], [SEP], ".", "?"):
//   input_ids       [1,L] int64
//   attention_mask  [1,L] bool    true for real tokens, false for padding
//   token_type_ids  [1,L] int64   zeros
//   position_ids    [1,L] int64   0 at [CLS]/[SEP]; inside a phrase 0,1,2,... restarting
//                                 after every special token; the closing "." takes the next
//                                 index of its phrase; 0 on padding
//   text_token_mask [1,L,L] bool  identity, plus a full block over each phrase including its
//                                 closing "."
// Post-processing (official `predict` with the remove_combined phrase rule, made exact):
//   prob = sigmoid(logit); a query slot is kept when max_t prob > box_threshold over the
//   caption's real tokens; tokens count when prob > text_threshold; counted tokens are mapped
//   to the phrase whose span holds them (word pieces only, specials excluded), and the label
//   is the phrase with the highest counted probability -- so "pink bottle" stays whole rather
//   than being cut to its first token. The logit reported is the slot's max prob. Slots whose
//   counted tokens fall in no phrase are dropped; labels are therefore always queries.

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "grasp/perception/tokenizer.hpp"
#include "grasp/proto/result.hpp"
#include "grasp/proto/scene.hpp"

namespace grasp::perception {

inline constexpr std::size_t kGdinoMaxTextLen = 256;  // GroundingDINO_SwinT_OGC max_text_len
inline constexpr std::size_t kGdinoNumQueries = 900;

struct PhraseSpan {
  std::size_t query_index = 0;  // index into the queries passed to encode_caption
  std::size_t begin = 0;        // first word-piece position
  std::size_t end = 0;          // one past the last word piece (= position of its closing ".")
};

struct EncodedCaption {
  std::size_t length = 0;  // L (including [CLS], [SEP] and padding)
  std::size_t real_tokens = 0;
  std::vector<std::int64_t> input_ids;
  std::vector<std::uint8_t> attention_mask;  // L, 0/1
  std::vector<std::int64_t> position_ids;
  std::vector<std::int64_t> token_type_ids;
  std::vector<std::uint8_t> text_token_mask;  // L*L row-major, 0/1
  std::vector<PhraseSpan> phrases;            // one per query, in order
  std::vector<std::int32_t> phrase_of_token;  // L, index into phrases or -1 (specials, padding)
};

struct CaptionOptions {
  std::size_t max_length = kGdinoMaxTextLen;  // error when the caption needs more tokens
  std::size_t pad_to = 0;                     // 0: L = real tokens; else pad to exactly this L
};

// Fails when a query is empty or tokenizes to nothing, when there are no queries, or when the
// caption exceeds max_length (we never truncate: a dropped query would silently vanish).
Result<EncodedCaption> encode_caption(const WordPieceTokenizer& tok, std::span<const std::string> queries,
                                      const CaptionOptions& options = {});
// As above, reusing `out`'s buffers.
Status encode_caption_into(const WordPieceTokenizer& tok, std::span<const std::string> queries,
                           const CaptionOptions& options, EncodedCaption& out);

std::string make_caption(std::span<const std::string> queries);  // "q1 . q2 ."

struct PostprocessOptions {
  double box_threshold = 0.35;
  double text_threshold = 0.25;
  double nms_iou = 0.0;  // > 0 enables per-label NMS at this IoU
  std::size_t max_detections = 100;
};

// logits: [num_queries, logit_stride] raw (pre-sigmoid), only the first caption.length
// columns are read; boxes: [num_queries, 4] normalized cx,cy,w,h. Returns the kept slots in
// query-slot order (upstream predict()'s order, unsorted); NMS and max_detections drop boxes
// without reordering the rest (max_detections keeps the highest logits).
std::vector<Detection> postprocess(std::span<const float> logits, std::size_t logit_stride,
                                   std::span<const float> boxes, std::size_t num_queries, const EncodedCaption& caption,
                                   std::span<const std::string> queries, const PostprocessOptions& options);

}  // namespace grasp::perception
