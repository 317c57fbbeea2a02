#pragma once
// The rule compiler's vocabulary: word -> kind (+ canonical form). Internal to planner/.

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace grasp::planner::lex {

enum class Kind : std::uint8_t {
  // object phrase words
  kColour,
  kTone,
  kMaterial,
  kShape,
  kSize,
  kCategory,
  kGeneric,
  kOnes,
  kEverything,
  kRest,
  kOther,
  kElse,
  kNon,
  kSized,
  kColoured,
  // structure
  kDet,
  kVerb,
  kSortVerb,
  kFiller,
  kLead,
  kPrep,
  kAnd,
  kOr,
  kComma,
  kStop,
  kColon,
  kNot,
  kExcept,
  kBut,
  kThen,
  kOf,
  kFrom,
  kMade,
  kOut,
  kThat,
  kBe,
  kBy,
  kAccording,
  kAttrKind,
  kApart,
  kThan,
  kAs,
  kFollows,
  // places
  kShelf,
  kUnit,
  kTop,
  kBottom,
  kMiddle,
  kCentre,
  kUpper,
  kLower,
  kLeft,
  kRight,
  kHalf,
  kSide,
  kCorner,
  kHand,
  kFar,
  kOrdinal,
  kNumber,
  kLast,
};

struct Token {
  std::string text;  // lowercase surface form
  Kind kind = Kind::kFiller;
  std::string canon;  // canonical word for attributes ("metallic" -> "metal", "cups" -> "cup")
  int value = 0;      // ordinal / number value
  bool plural = false;
};

struct Tokens {
  std::vector<Token> tokens;
  std::vector<std::string> unknown;  // words not in the lexicon, in order, deduplicated
};

// Splits on whitespace, hyphens and slashes; ",;:.!?" become tokens; "'s" is dropped.
Tokens tokenize(std::string_view text, const std::vector<std::string>& extra_categories);

// Canonical words of one kind, for documentation and prompts.
std::vector<std::string> words_of(Kind kind);

}  // namespace grasp::planner::lex
