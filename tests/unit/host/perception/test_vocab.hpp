#pragma once
// A small BERT-style vocabulary for tokenizer and caption tests (ids = line numbers).

#include <string>
#include <vector>

#include "grasp/perception/tokenizer.hpp"

namespace grasp::perception::testing {

inline std::vector<std::string> small_vocab_lines() {
  return {"[PAD]",   "[UNK]", "[CLS]",  "[SEP]", ".",     "?",      "!",     ",",      "pink", "bottle", "blue",
          "objects", "metal", "things", "un",    "##aff", "##able", "creme", "brulee", "red",  "cube",   "##s",
          "ball",    "a",     "##b",    "##c",   "abc",   "红",     "-",     "yellow", "tape", "##ing",  "##a"};
}

inline WordPieceTokenizer small_tokenizer() {
  auto t = WordPieceTokenizer::from_lines(small_vocab_lines(), "test vocab");
  return std::move(t).value();
}

}  // namespace grasp::perception::testing
