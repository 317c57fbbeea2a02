#pragma once
// The rule compiler's first half: instruction words -> a plain tree of what was said, before
// any workspace geometry. Pure, no I/O. rule_lowering (private) turns the tree into a
// GoalState over a workspace; compile_instruction() (rule_compiler.hpp) composes the two.
//
// The grammar (recursive descent over the lexicon in src/lexicon.cpp):
//
//   instruction := [header] clause { separator clause }
//   header      := sort-verb targets [into N groups] [by colour|material|...] (":" | ",") -- the
//                  noun of noun-less groups later ("sort the cups by colour: red on top, ...")
//   clause      := [verb] targets [go|should be|...] places
//                | places [","] [verb] targets
//   targets     := np { (and | or | ",") np } [ (except | but not | other than) np { ... } ]
//   np          := [det] { [non] modifier | descriptor | word } [with|of words]
//                  [made of material | that are [not] modifier...]
//                | the rest [of np] | everything [else] | the other/remaining np
//
// The object words are open: a word the lexicon does not know ("bubble", "wrap", "T") is part
// of the object description and reaches the detector query as said. The lexicon knows the
// structure (verbs, places, conjunctions, exclusions) and the attribute words. The trailing run
// of nouns and unknown words is the noun ("bubble wrap", "letter T", "pepper shakers"); what
// precedes it describes it ("shiny metal"). "A and B N" is one object when N is singular
// ("the black and yellow screwdriver"), two groups when it is plural ("red and blue cups").
//
// Refused, with what is missing named: no object ("no object: say what goes on the top
// shelf"), no destination ("no destination: say where the blue cups go"), and text that is not
// a placement request at all (no verb and no place, or a question).
//   places      := place { (and | ",") place }
//   place       := [prep] [the] ( shelf-ref [[on the] side] | side [of the shelf-ref]
//                                | corner | half [of the shelf-ref] )
//
// Shelves are kept as words ("the bottom two", "the fourth from the top"): how many shelves
// exist, and so whether "the fourth shelf" or "the middle shelf" is one, is the lowering's
// question.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "grasp/planner/workspace.hpp"
#include "grasp/proto/goal.hpp"

namespace grasp::planner::rules {

// The attribute kind a modifier word names. The detector query orders modifiers by kind
// (descriptor, size, shape, colour, material: "small round red plastic cups"). A descriptor
// ("striped" in "cups that are striped") is no attribute of the goal state.
enum class ModifierKind : std::uint8_t { kSize, kShape, kColour, kMaterial, kDescriptor };

struct Modifier {
  ModifierKind kind = ModifierKind::kColour;
  std::string surface;  // as typed ("metallic", "dark blue"), used in the detector phrase
  std::string canon;    // canonical ("metal"), used in the attributes
};

// Which objects a phrase picks out, beyond its words.
enum class Scope : std::uint8_t {
  kDescribed,   // the objects the words describe ("the blue cups")
  kEverything,  // "everything", "anything"
  kRest,        // "the rest", "everything else", "the other cups": what no other group claims
};

// One object description: a span of the instruction's words, with the modifiers and noun
// read from it. "red and blue cups" is two phrases ("red", "blue cups"); the noun-less one
// borrows its noun in the lowering.
// One word before the noun, in the order said. A modifier word stands for the next entry of
// ObjectPhrase::modifiers (the query orders the modifiers by kind); any other word is kept.
struct DescribingWord {
  std::string surface;  // "shiny", "and"; empty for a modifier
  bool modifier = false;
  friend bool operator==(const DescribingWord&, const DescribingWord&) = default;
};

struct ObjectPhrase {
  std::string text;                   // the words as tokenized ("all the blue objects")
  std::vector<Modifier> modifiers;    // in the order said, those before the noun first
  std::vector<Modifier> negated;      // "non-metal", "that are not white"
  std::vector<DescribingWord> words;  // the words before the noun ("shiny", modifier slots)
  std::string noun;                   // as said ("cups", "bubble wrap", "letter T"); empty: borrowed
  std::string category;               // its canonical singular ("cup", "bubble wrap"), if any
  std::string tail;                   // "with lids", "of tissues": after the noun, kept as said
  bool plural = false;                // the noun is plural ("cups"; not "screwdriver", "scissors")
  bool determiner = false;            // began with "the", "all", ...
  Scope scope = Scope::kDescribed;
  std::vector<ObjectPhrase> excluded;  // "except the red ones", "other than the lids"
};

// One shelf reference of a destination, as said; the lowering maps it onto the workspace.
struct ShelfTerm {
  enum class Kind : std::uint8_t {
    kAll,           // "the shelves", "the shelf unit", a side with no shelf named
    kTop,           // "top shelf", "upper shelf", bare "top", a top corner's shelf
    kBottom,        // "bottom shelf", "lowest shelf", bare "bottom", a bottom corner's shelf
    kMiddle,        // "middle shelf": only with an odd number of shelves
    kAllButBottom,  // "upper shelves"
    kAllButTop,     // "lower shelves"
    kFromTop,       // the `count`-th from the top: "second shelf", "shelf 2", "3rd from the top"
    kFromBottom,    // the `count`-th from the bottom: "second shelf from the bottom"
    kTopCount,      // the top `count` shelves: "top two shelves"
    kBottomCount,   // the bottom `count` shelves: "bottom two shelves", "the two lowest shelves"
  };
  Kind kind = Kind::kAll;
  int count = 0;     // ordinal or quantity, for the kFrom* and k*Count kinds
  std::string said;  // how errors name it ("fourth shelf", "top five shelves")
  friend bool operator==(const ShelfTerm&, const ShelfTerm&) = default;
};

// One destination phrase: "on the left side of the bottom two shelves".
struct Destination {
  std::string text;                // the words as tokenized
  std::vector<ShelfTerm> shelves;  // their union; empty for a vertical half or a bare "the middle"
  Column column = Column::kAll;
  VerticalHalf half = VerticalHalf::kNone;
  bool corner = false;         // named as a corner ("top left corner")
  bool bare_vertical = false;  // a bare "top" / "bottom" ("on top"): a bare "the middle" is a shelf
  bool bare_side = false;      // a side with no shelf ("on the left"): a bare "the middle" is a column
};

// One clause: what goes where. "Put the red and blue cups on the top shelf".
struct Clause {
  std::string text;                       // the clause's words, for errors
  std::vector<ObjectPhrase> objects;      // one per group
  std::vector<Destination> destinations;  // all of them make one region
};

struct ParsedInstruction {
  std::string instruction;             // as given
  std::optional<ObjectPhrase> header;  // "sort the blocks by colour:" names the objects
  std::vector<Clause> clauses;
  // Why the words could not be parsed, if they could not.
  std::optional<Error> error;
  // Every destination read, in reading order, including those of a clause the parser then
  // gave up on: the lowering reports a shelf the workspace lacks before a later parse error,
  // so the user fixes the first mistake first.
  std::vector<Destination> destinations_read;
};

struct ParseOptions {
  // Extra category nouns (singular, lowercase): like the built-in ones, their plurals are
  // recognized and their canonical form lands in the attributes. Any other word is an open
  // object word anyway.
  std::vector<std::string> extra_categories;
};

// instruction: must be at most kMaxInstructionChars. Unknown words are object words.
ParsedInstruction parse_instruction(std::string_view instruction, const ParseOptions& options = {});

// The error for an instruction over kMaxInstructionChars, checked before anything else.
Status check_instruction_length(std::string_view instruction);

}  // namespace grasp::planner::rules
