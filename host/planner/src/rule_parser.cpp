// The rule parser: instruction and clauses, and what is refused (not a placement request, no
// object, no destination). Object phrases are in rule_objects.cpp, destinations in
// rule_places.cpp; the grammar is in include/grasp/planner/rule_parser.hpp.
#include "grasp/planner/rule_parser.hpp"

#include <algorithm>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "rule_grammar.hpp"

namespace grasp::planner::rules {
namespace {

// Not a placement request at all: no placing verb and no place, or a question.
std::optional<Error> not_a_placement(const std::vector<lex::Token>& tokens, std::string_view instruction) {
  using lex::Kind;
  const auto first = std::find_if(tokens.begin(), tokens.end(), [](const lex::Token& t) {
    return t.kind != Kind::kLead && t.kind != Kind::kComma && t.kind != Kind::kStop;
  });
  if (first == tokens.end()) return std::nullopt;
  const bool question = first->kind == Kind::kQuestion;
  const bool placing = std::any_of(tokens.begin(), tokens.end(), [](const lex::Token& t) {
    switch (t.kind) {
      case Kind::kVerb:
      case Kind::kSortVerb:
      case Kind::kFiller:
      case Kind::kShelf:
      case Kind::kUnit:
      case Kind::kTop:
      case Kind::kBottom:
      case Kind::kMiddle:
      case Kind::kCentre:
      case Kind::kUpper:
      case Kind::kLower:
      case Kind::kLeft:
      case Kind::kRight:
      case Kind::kHalf:
      case Kind::kSide:
      case Kind::kCorner:
        return true;
      default:
        return false;
    }
  });
  if (placing && !question) return std::nullopt;
  return make_error(ErrorCode::kInvalidArgument,
                    "not a placement request: \"" + std::string(instruction) + "\" " +
                        (question ? "is a question" : "names no place and no placing verb") +
                        " (say what goes where, e.g. \"put the blue objects on the top shelf\")");
}

}  // namespace

std::string Grammar::span_text(std::size_t a, std::size_t b) const {
  std::string out;
  for (std::size_t k = a; k < b && k < t_.size(); ++k) {
    const bool punct = t_[k].kind == Kind::kComma || t_[k].kind == Kind::kStop || t_[k].kind == Kind::kColon;
    if (!out.empty() && !punct) out += ' ';
    out += t_[k].text;
  }
  return out;
}

Status Grammar::not_understood(std::size_t clause_start) const {
  std::size_t clause_end = clause_start;
  while (clause_end < t_.size() && t_[clause_end].kind != Kind::kStop) ++clause_end;
  const std::size_t at = std::min(far_, t_.size());
  const std::string clause_text = span_text(clause_start, clause_end);
  if (at >= clause_end) {
    return make_error(ErrorCode::kInvalidArgument, "no destination: say where the objects of \"" + clause_text +
                                                       "\" go (e.g. \"on the top shelf\")");
  }
  std::size_t word_end = at + 1;
  // Quote the unparsed word with its neighbour so the user can find it.
  while (word_end < clause_end && word_end < at + 2 && !is_separator(t_[word_end].kind)) ++word_end;
  return make_error(ErrorCode::kInvalidArgument,
                    "did not understand \"" + span_text(at, word_end) + "\" in \"" + clause_text + "\"");
}

Status Grammar::parse(std::vector<Clause>& clauses, std::optional<ObjectPhrase>& header) {
  while (true) {
    skip_separators();
    if (at_end()) break;
    const std::size_t start = i_;
    far_ = i_;
    Clause c;
    std::optional<ObjectPhrase> h;
    if (!clause(c, h)) {
      if (error_) return *error_;
      return not_understood(start);
    }
    if (!at_end() && !is_separator(peek().kind) && !is(Kind::kLead)) {
      far_ = std::max(far_, i_);
      return not_understood(start);
    }
    c.text = span_text(start, i_);
    if (h) {
      if (header || !clauses.empty()) {
        return make_error(
            ErrorCode::kInvalidArgument,
            "did not understand \"" + c.text + "\": a \"sort ... by ...\" header must come first and only once");
      }
      header = std::move(h);
    } else {
      clauses.push_back(std::move(c));
    }
  }
  return {};
}

void Grammar::skip_separators() {
  while (!at_end() && (is_separator(peek().kind) || is(Kind::kLead))) advance();
}

void Grammar::skip_lead() {
  while (true) {
    if (accept(Kind::kLead) || accept(Kind::kAdverb)) continue;
    // "can you ..." ("can" is also a category noun)
    if (peek().text == "can" && peek(1).text == "you") {
      advance(2);
      continue;
    }
    break;
  }
}

bool Grammar::clause(Clause& c, std::optional<ObjectPhrase>& header) {
  skip_lead();
  if (is(Kind::kNever) || (is(Kind::kNot) && is(Kind::kVerb, 1))) {
    fail("cannot plan \"" + span_text(i_, clause_end()) +
         "\": a goal state says where objects go, not where they must not (say where they go)");
    return false;
  }
  const std::size_t save = i_;
  // Place first: "on the top shelf, put the blue objects".
  {
    std::vector<Destination> places;
    if (place_list(places)) {
      accept(Kind::kComma);
      skip_lead();
      accept(Kind::kVerb) || accept(Kind::kSortVerb);
      skip(Kind::kFiller);
      skip(Kind::kAdverb);
      if (targets(c.objects)) {
        c.destinations = std::move(places);
        return true;
      }
    }
    if (error_) return false;
    i_ = save;
    c.objects.clear();
  }
  return verb_clause(c, header);
}

// [verb] targets [fillers] places, or a "sort ... by ..." header.
bool Grammar::verb_clause(Clause& c, std::optional<ObjectPhrase>& header) {
  const bool sort_verb = accept(Kind::kSortVerb);
  // An unknown verb before a determiner: "toss the cups onto the top shelf".
  if (!sort_verb && !accept(Kind::kVerb) && is(Kind::kOpen) && is(Kind::kDet, 1)) advance();
  skip(Kind::kFiller);
  skip(Kind::kAdverb);
  const std::size_t verb_end = i_;
  if (!targets(c.objects)) return no_object(verb_end);
  fillers();
  if (place_list(c.destinations)) {
    skip(Kind::kAdverb);
    return true;
  }
  if (error_) return false;
  // Header: "sort the blocks by colour:" -- names the objects, the places follow.
  if (sort_verb && c.objects.size() == 1 && header_tail()) {
    header = c.objects.front();
    c.objects.clear();
    return true;
  }
  return objects_without_place(c.objects);
}

// Objects read, then no place: say so when nothing else follows or a place word does not
// make a place; anything else is a word the grammar did not understand.
bool Grammar::objects_without_place(const std::vector<ObjectPhrase>& objects) {
  std::string what;
  for (std::size_t k = 0; k < objects.size(); ++k) {
    what += (k == 0 ? "" : k + 1 == objects.size() ? " and " : ", ") + objects[k].text;
  }
  if (at_end() || is(Kind::kStop) || is(Kind::kColon)) {
    fail("no destination: say where " + what + " go (e.g. \"on the top shelf\")");
    return false;
  }
  if (is(Kind::kPrep)) {
    const std::size_t end = clause_end();
    if (i_ + 1 >= end) {
      fail("no destination: say where " + what + " go (e.g. \"on the top shelf\")");
    } else {
      fail("no destination: \"" + span_text(i_, end) +
           "\" is not a place on the shelves (say e.g. \"on the top shelf\", \"on the left\")");
    }
  }
  return false;
}

// No object read after the verb: a place there means the object is missing ("put it on the
// top shelf", "put on the top shelf").
bool Grammar::no_object(std::size_t verb_end) {
  if (error_) return false;
  const std::size_t save = i_;
  const bool pronoun = accept(Kind::kPronoun) || accept(Kind::kDet);
  skip(Kind::kAdverb);
  fillers();
  std::vector<Destination> places;
  const std::size_t place_start = i_;
  if (place_list(places)) {
    std::string message = "no object: ";
    if (pronoun) {
      message += '"';
      message += span_text(verb_end, verb_end + 1);
      message += "\" names no objects; ";
    }
    message += "say what goes " + span_text(place_start, i_) + " (e.g. \"the blue cups\")";
    fail(std::move(message));
    return false;
  }
  i_ = save;
  return false;
}

std::size_t Grammar::clause_end() const {
  std::size_t end = i_;
  while (end < t_.size() && t_[end].kind != Kind::kStop && t_[end].kind != Kind::kComma) ++end;
  return end;
}

// The rest of a header after its objects: [by colour [and size] | according to material]
// [as follows], then the end or ":" / "," / ".".
bool Grammar::header_tail() {
  // "into three groups", "into 3 piles"
  if (peek().text == "into" && is(Kind::kNumber, 1) && (is(Kind::kOpen, 2) || is(Kind::kGeneric, 2))) advance(3);
  const std::size_t hs = i_;
  if (accept(Kind::kBy) || (accept(Kind::kAccording) && accept(Kind::kPrep))) {
    if (!accept(Kind::kAttrKind)) {
      i_ = hs;
      return false;
    }
    while ((is(Kind::kAnd) || is(Kind::kOr)) && is(Kind::kAttrKind, 1)) advance(2);
  }
  if (accept(Kind::kAs) && !accept(Kind::kFollows)) return false;
  return at_end() || is(Kind::kColon) || is(Kind::kComma) || is(Kind::kStop);
}

// "should go", "goes", "need to be placed", "are to go" between the objects and the place.
void Grammar::fillers() {
  while (true) {
    if (accept(Kind::kFiller) || accept(Kind::kBe) || accept(Kind::kAdverb)) continue;
    if (peek().text == "to" && (is(Kind::kFiller, 1) || is(Kind::kBe, 1))) {
      advance();
      continue;
    }
    break;
  }
}

Status check_instruction_length(std::string_view instruction) {
  if (instruction.size() <= kMaxInstructionChars) return {};
  return make_error(ErrorCode::kInvalidArgument, "instruction: must be at most " +
                                                     std::to_string(kMaxInstructionChars) + " characters, got " +
                                                     std::to_string(instruction.size()));
}

ParsedInstruction parse_instruction(std::string_view instruction, const ParseOptions& options) {
  ParsedInstruction out;
  out.instruction = std::string(instruction);
  if (auto st = check_instruction_length(instruction); !st.ok()) {
    out.error = st.error();
    return out;
  }
  auto tokens = lex::tokenize(instruction, options.extra_categories);
  if (auto e = not_a_placement(tokens, instruction)) {
    out.error = std::move(e);
    return out;
  }
  Grammar grammar(std::move(tokens));
  if (auto st = grammar.parse(out.clauses, out.header); !st.ok()) out.error = st.error();
  out.destinations_read = grammar.take_destinations_read();
  return out;
}

}  // namespace grasp::planner::rules
