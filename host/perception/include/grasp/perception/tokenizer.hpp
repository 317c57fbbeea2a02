#pragma once
// BERT-uncased WordPiece tokenizer (what GroundingDINO's text encoder, bert-base-uncased, uses),
// reading the model's vocab.txt (one token per line, id = line number from 0).
//
// Basic tokenization, as HuggingFace BasicTokenizer(do_lower_case=True):
//   - clean: drop NUL, U+FFFD and control characters; any whitespace becomes a space;
//     invalid UTF-8 bytes are treated as U+FFFD (and so dropped);
//   - CJK ideographs are split into single-character words;
//   - lowercase and strip accents. There is no ICU here, so both are table-driven and cover
//     ASCII, Latin-1 Supplement and Latin Extended-A (the letters with a canonical NFD
//     decomposition lose their accent: "Crème Brûlée" -> "creme brulee"; letters without one,
//     like "ø", "ł", "æ", "ß", stay as they are, as NFD leaves them), Greek and Cyrillic basic
//     upper case, and combining marks U+0300-U+036F (dropped). Other scripts pass through
//     unchanged.
//   - punctuation splitting: ASCII punctuation (all non-alphanumeric printable ASCII, as BERT
//     does), Latin-1 punctuation, General Punctuation U+2000-U+206F and CJK punctuation
//     U+3000-U+303F become single-character words.
// WordPiece: greedy longest-match-first over each word; continuation pieces carry "##"; a
// word with no full segmentation, or longer than 100 code points, becomes [UNK].
//
// Lifecycle: from_file()/from_lines() once; tokenize() is const and thread-safe.

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "grasp/proto/result.hpp"

namespace grasp::perception {

class WordPieceTokenizer {
 public:
  static constexpr std::size_t kMaxCharsPerWord = 100;

  // Requires [UNK], [CLS], [SEP] and "." in the vocabulary (GroundingDINO needs all four);
  // the error names the file and the missing token.
  static Result<WordPieceTokenizer> from_file(const std::filesystem::path& vocab_txt);
  static Result<WordPieceTokenizer> from_lines(std::vector<std::string> lines, std::string_view source = "vocab");

  // Basic tokenization only (lowercased, accent-stripped, punctuation-split words).
  [[nodiscard]] std::vector<std::string> basic_tokenize(std::string_view text) const;
  // Full tokenization to vocabulary ids (no [CLS]/[SEP]).
  [[nodiscard]] std::vector<std::int64_t> tokenize(std::string_view text) const;
  // Appends to `out` instead of allocating a fresh vector.
  void tokenize_into(std::string_view text, std::vector<std::int64_t>& out) const;

  [[nodiscard]] std::int64_t id_of(std::string_view token) const;  // -1 when absent
  [[nodiscard]] const std::string& token_of(std::int64_t id) const;
  [[nodiscard]] std::size_t vocab_size() const noexcept { return tokens_.size(); }

  [[nodiscard]] std::int64_t unk_id() const noexcept { return unk_; }
  [[nodiscard]] std::int64_t cls_id() const noexcept { return cls_; }
  [[nodiscard]] std::int64_t sep_id() const noexcept { return sep_; }
  [[nodiscard]] std::int64_t pad_id() const noexcept { return pad_; }  // [PAD], or 0 when absent
  [[nodiscard]] std::int64_t period_id() const noexcept { return period_; }
  [[nodiscard]] std::int64_t question_id() const noexcept { return question_; }  // -1 when absent

 private:
  WordPieceTokenizer() = default;
  void wordpiece(const std::u32string& word, std::vector<std::int64_t>& out) const;

  struct StringHash {
    using is_transparent = void;
    std::size_t operator()(std::string_view s) const noexcept { return std::hash<std::string_view>{}(s); }
  };
  std::unordered_map<std::string, std::int64_t, StringHash, std::equal_to<>> ids_;
  std::vector<std::string> tokens_;
  std::int64_t unk_ = -1, cls_ = -1, sep_ = -1, pad_ = 0, period_ = -1, question_ = -1;
};

}  // namespace grasp::perception
