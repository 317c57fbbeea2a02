// The rule parser: instruction, clauses and object phrases. Destinations are in
// rule_places.cpp; the grammar is in include/grasp/planner/rule_parser.hpp.
#include "grasp/planner/rule_parser.hpp"

#include <optional>
#include <utility>

#include "rule_grammar.hpp"

namespace grasp::planner::rules {
namespace {

std::optional<ModifierKind> modifier_kind(lex::Kind k) {
  switch (k) {
    case lex::Kind::kSize:
      return ModifierKind::kSize;
    case lex::Kind::kShape:
      return ModifierKind::kShape;
    case lex::Kind::kColour:
      return ModifierKind::kColour;
    case lex::Kind::kMaterial:
      return ModifierKind::kMaterial;
    default:
      return std::nullopt;
  }
}

template <typename T>
void append(std::vector<T>& to, const std::vector<T>& from) {
  to.insert(to.end(), from.begin(), from.end());
}

Error unknown_words(const std::vector<std::string>& unknown) {
  std::string words;
  for (std::size_t k = 0; k < unknown.size(); ++k) {
    words += (k ? ", \"" : "\"") + unknown[k] + "\"";
  }
  return make_error(ErrorCode::kInvalidArgument,
                    "did not understand " + words + " (not in the vocabulary; see host/planner/README.md)");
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
    return make_error(ErrorCode::kInvalidArgument,
                      "no place given in \"" + clause_text + "\" (say where, e.g. \"on the top shelf\")");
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
    if (accept(Kind::kLead)) continue;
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
  const std::size_t save = i_;
  // Place first: "on the top shelf, put the blue objects".
  {
    std::vector<Destination> places;
    if (place_list(places)) {
      accept(Kind::kComma);
      skip_lead();
      accept(Kind::kVerb) || accept(Kind::kSortVerb);
      skip(Kind::kFiller);
      if (targets(c.objects)) {
        c.destinations = std::move(places);
        return true;
      }
    }
    if (error_) return false;
    i_ = save;
    c.objects.clear();
  }
  const bool sort_verb = accept(Kind::kSortVerb);
  if (!sort_verb) accept(Kind::kVerb);
  skip(Kind::kFiller);
  if (!targets(c.objects)) return false;
  fillers();
  if (place_list(c.destinations)) return true;
  if (error_) return false;
  // Header: "sort the blocks by colour:" -- names the objects, the places follow.
  if (sort_verb && c.objects.size() == 1 && header_tail()) {
    header = c.objects.front();
    c.objects.clear();
    return true;
  }
  return false;
}

// The rest of a header after its objects: [by colour [and size] | according to material]
// [as follows], then the end or ":" / "," / ".".
bool Grammar::header_tail() {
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
    if (accept(Kind::kFiller) || accept(Kind::kBe)) continue;
    if (peek().text == "to" && (is(Kind::kFiller, 1) || is(Kind::kBe, 1))) {
      advance();
      continue;
    }
    break;
  }
}

bool Grammar::targets(std::vector<ObjectPhrase>& out) {
  auto first = noun_phrase();
  if (!first) return false;
  out.push_back(std::move(*first));
  while (true) {
    const std::size_t save = i_;
    bool sep = false;
    if (accept(Kind::kComma)) sep = true;
    if (accept(Kind::kAnd) || accept(Kind::kOr)) sep = true;
    if (accept(Kind::kAs)) {  // "as well as"
      if (!(accept_text("well") && accept(Kind::kAs))) {
        i_ = save;
        break;
      }
      sep = true;
    }
    if (!sep) break;
    auto next = noun_phrase();
    if (!next) {
      i_ = save;
      break;
    }
    out.push_back(std::move(*next));
  }
  return exclusions(out);
}

// Exclusions apply to every phrase of the list: "cups and bowls except the red ones".
bool Grammar::exclusions(std::vector<ObjectPhrase>& out) {
  const std::size_t save = i_;
  accept(Kind::kComma);
  bool except = false;
  if (accept(Kind::kExcept))
    except = true;
  else if (accept(Kind::kBut))
    except = accept(Kind::kNot) || accept(Kind::kExcept);
  else if (accept(Kind::kOther))
    except = accept(Kind::kThan);
  else if (accept(Kind::kApart))
    except = accept(Kind::kFrom);
  if (!except) {
    i_ = save;
    return true;
  }
  std::vector<ObjectPhrase> excluded;
  auto ex = noun_phrase();
  if (!ex) return false;
  excluded.push_back(std::move(*ex));
  while (true) {
    const std::size_t s2 = i_;
    accept(Kind::kComma);
    if (!(accept(Kind::kAnd) || accept(Kind::kOr) || i_ != s2)) break;
    auto more = noun_phrase();
    if (!more) {
      i_ = s2;
      break;
    }
    excluded.push_back(std::move(*more));
  }
  for (auto& np : out) append(np.excluded, excluded);
  return true;
}

bool Grammar::modifiers(std::vector<Modifier>& mods, std::vector<Modifier>& neg) {
  bool any = false;
  while (true) {
    bool negated = false;
    const std::size_t save = i_;
    if (accept(Kind::kNon)) negated = true;
    if (is(Kind::kTone) && is(Kind::kColour, 1)) {
      Modifier m{ModifierKind::kColour, peek().text + " " + peek(1).text, peek().canon + " " + peek(1).canon};
      advance(2);
      (negated ? neg : mods).push_back(std::move(m));
    } else if (auto kind = modifier_kind(peek().kind)) {
      const Token& tk = peek();
      (negated ? neg : mods).push_back(Modifier{*kind, tk.text, tk.canon});
      advance();
      if (tk.kind == Kind::kSize) accept(Kind::kSized);
      if (tk.kind == Kind::kColour) accept(Kind::kColoured);
    } else {
      i_ = save;
      return any;
    }
    any = true;
  }
}

std::optional<ObjectPhrase> Grammar::noun_phrase() {
  const std::size_t start = i_;
  auto np = noun_phrase_words();
  if (np) np->text = span_text(start, i_);
  return np;
}

std::optional<ObjectPhrase> Grammar::noun_phrase_words() {
  const std::size_t save = i_;
  ObjectPhrase np;
  while (accept(Kind::kDet) || accept(Kind::kOf)) {
  }
  bool core_optional = false;
  if (accept(Kind::kRest)) {
    np.scope = Scope::kRest;
    core_optional = true;
    if (!accept(Kind::kOf)) return np;
    skip(Kind::kDet);
  } else if (is(Kind::kOther)) {
    const bool plural = peek().plural;  // "the others"
    advance();
    np.scope = Scope::kRest;
    core_optional = true;
    if (plural) return np;
  } else if (accept(Kind::kEverything)) {
    np.scope = accept(Kind::kElse) ? Scope::kRest : Scope::kEverything;
    return np;
  }
  const bool any_mod = modifiers(np.modifiers, np.negated);
  bool noun = false;
  if (is(Kind::kCategory)) {
    np.noun = peek().text;
    np.category = peek().canon;
    advance();
    noun = true;
  } else if (is(Kind::kGeneric)) {
    np.noun = peek().text;
    advance();
    noun = true;
  } else if (accept(Kind::kOnes)) {
    noun = true;  // "the red ones": the noun is borrowed later
  }
  if (np.scope == Scope::kRest) accept(Kind::kElse);
  post_modifiers(np);
  if (!any_mod && !noun && !core_optional) {
    i_ = save;
    return std::nullopt;
  }
  return np;
}

// "made of metal", "that are not red", "which are small".
void Grammar::post_modifiers(ObjectPhrase& np) {
  while (true) {
    const std::size_t s2 = i_;
    if (accept(Kind::kMade)) {
      accept(Kind::kOut);
      if (!accept(Kind::kOf)) {
        i_ = s2;
        return;
      }
      skip(Kind::kDet);
      std::vector<Modifier> m;
      std::vector<Modifier> n;
      if (!modifiers(m, n)) {
        i_ = s2;
        return;
      }
      for (auto& x : m) {
        if (x.surface == "wood") x.surface = "wooden";  // "things made of wood" -> "wooden things"
      }
      append(np.modifiers, m);
      append(np.negated, n);
      continue;
    }
    if (accept(Kind::kThat)) {
      if (!accept(Kind::kBe)) {
        i_ = s2;
        return;
      }
      const bool negated = accept(Kind::kNot);
      if (accept(Kind::kMade)) {
        accept(Kind::kOut);
        if (!accept(Kind::kOf)) {
          i_ = s2;
          return;
        }
      }
      std::vector<Modifier> m;
      std::vector<Modifier> n;
      if (!modifiers(m, n)) {
        i_ = s2;
        return;
      }
      append(negated ? np.negated : np.modifiers, m);
      append(np.negated, n);
      continue;
    }
    return;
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
  // Every word must be known; an open vocabulary would let unknown ones into object phrases.
  auto lexed = lex::tokenize(instruction, options.extra_categories);
  if (!lexed.unknown.empty()) {
    out.error = unknown_words(lexed.unknown);
    return out;
  }
  Grammar grammar(std::move(lexed.tokens));
  if (auto st = grammar.parse(out.clauses, out.header); !st.ok()) out.error = st.error();
  out.destinations_read = grammar.take_destinations_read();
  return out;
}

}  // namespace grasp::planner::rules
