#pragma once
// The rule compiler's vocabulary: word -> kind (+ canonical form). Internal to planner/.
// The vocabulary is for the instruction's structure (verbs, places, conjunctions) and for the
// attributes the embedded detector grounds (colours, materials, shapes, sizes); it is not a
// closed list of objects. A word it does not know is an open word (Kind::kOpen): part of an
// object description, passed through to the detector query.

#include <cstdint>
#include <span>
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
  kDescriptor,  // "shiny", "striped": describes an object but is no detector attribute
  kOpen,        // not in the vocabulary: an object word the detector is asked about as said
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
  kWith,      // "cups with lids", "box of tissues" keep the rest of the description
  kAdverb,    // "carefully", "away": says how, not what or where; skipped
  kPronoun,   // "it", "them": names no objects
  kQuestion,  // "what", "how": a question is not a placement request
  kNever,     // "don't", "never": a placement the goal state cannot express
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
  std::string text;     // lowercase surface form
  std::string surface;  // as the query shows it: lowercase, except all-capital words ("T", "USB")
  Kind kind = Kind::kFiller;
  std::string canon;  // canonical word for attributes ("metallic" -> "metal", "cups" -> "cup")
  int value = 0;      // ordinal / number value
  bool plural = false;
};

// Splits on whitespace, hyphens and slashes; ",;:.!?" become tokens, "&" is "and"; "'s" is
// dropped. Unknown words become kOpen tokens whose canon is their singular ("wraps" -> "wrap"),
// or kDescriptor when they end like an adjective ("-ed", "-ish", "-ful", ...).
std::vector<Token> tokenize(std::string_view text, const std::vector<std::string>& extra_categories);

// The singular of an English noun by its ending ("batteries" -> "battery", "boxes" -> "box",
// "cups" -> "cup"); words that do not look plural are returned as they are.
std::string singular(const std::string& word);
// Whether a word looks plural by its ending ("cups", not "glass", "bus", "T").
bool looks_plural(const std::string& word);

// Canonical words of one kind, for documentation and prompts.
std::vector<std::string> words_of(Kind kind);

// The word table (lexicon_words.cpp).
struct Entry {
  Kind kind;
  const char* canon;  // nullptr: the word itself
  int value;
};
struct Word {
  const char* word;
  Entry entry;
};
std::span<const Word> word_table();

}  // namespace grasp::planner::lex
