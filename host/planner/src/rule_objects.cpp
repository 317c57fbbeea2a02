// The rule parser: object phrases. Their words are open -- anything the lexicon does not know
// is an object word -- so a phrase ends at a structure word (a verb, a place, a conjunction,
// an exclusion), not at an unknown one. The grammar is in include/grasp/planner/rule_parser.hpp.
#include <optional>
#include <string>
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

// Words that name the object itself: a run of them ends the phrase's description.
bool is_noun_word(lex::Kind k) {
  return k == lex::Kind::kOpen || k == lex::Kind::kCategory || k == lex::Kind::kGeneric;
}

// Words that may stand in an object description at all.
bool is_object_word(lex::Kind k) {
  return is_noun_word(k) || modifier_kind(k) || k == lex::Kind::kDescriptor || k == lex::Kind::kTone ||
         k == lex::Kind::kNon;
}

// "red" before "and blue screwdriver": only modifiers, nothing else said about the object.
bool only_modifiers(const ObjectPhrase& np) {
  return np.noun.empty() && np.scope == Scope::kDescribed && np.tail.empty() && np.excluded.empty() &&
         !np.modifiers.empty() && np.negated.empty();
}

// "the black and yellow screwdriver": one object of both colours, as the detector reads it.
ObjectPhrase joined(ObjectPhrase a, const ObjectPhrase& b) {
  a.text += " and " + b.text;
  a.words.push_back(DescribingWord{"and", false});
  append(a.words, b.words);
  append(a.modifiers, b.modifiers);
  append(a.negated, b.negated);
  a.noun = b.noun;
  a.category = b.category;
  a.tail = b.tail;
  a.plural = b.plural;
  return a;
}

}  // namespace

bool Grammar::targets(std::vector<ObjectPhrase>& out) {
  auto first = noun_phrase();
  if (!first) return false;
  out.push_back(std::move(*first));
  while (true) {
    const std::size_t save = i_;
    bool sep = false;
    const bool comma = accept(Kind::kComma);
    const bool plain_and = is(Kind::kAnd);
    if (accept(Kind::kAnd) || accept(Kind::kOr)) sep = true;
    if (comma) sep = true;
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
    // "A and B N" with N singular names one object; with N plural, two groups.
    if (plain_and && !comma && only_modifiers(out.back()) && !next->determiner && !next->noun.empty() &&
        !next->plural && next->scope == Scope::kDescribed) {
      out.back() = joined(std::move(out.back()), *next);
      continue;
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

// Known attribute words: "dark blue", "lime green" (a shade of a colour is one colour),
// "red coloured", "small sized", "non-metal".
bool Grammar::modifiers(std::vector<Modifier>& mods, std::vector<Modifier>& neg) {
  bool any = false;
  while (true) {
    bool negated = false;
    const std::size_t save = i_;
    if (accept(Kind::kNon)) negated = true;
    if ((is(Kind::kTone) || is(Kind::kColour)) && is(Kind::kColour, 1)) {
      Modifier m{ModifierKind::kColour, peek().text + " " + peek(1).text, peek().canon + " " + peek(1).canon};
      advance(2);
      accept(Kind::kColoured);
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

// The words before and of the noun, in the order said. The trailing run of noun words is the
// noun ("bubble wrap", "toy cars", "letter T"); the words before it describe it.
bool Grammar::describing_words(ObjectPhrase& np) {
  struct Noun {
    std::string surface, canon;
    bool plural;
    bool generic;
  };
  std::vector<Noun> run;  // noun words since the last describing word
  bool any = false;
  while (!at_end() && is_object_word(peek().kind)) {
    std::vector<Modifier> mods;
    std::vector<Modifier> neg;
    if (modifiers(mods, neg)) {
      for (const auto& r : run) np.words.push_back(DescribingWord{r.surface, false});
      run.clear();
      for (std::size_t k = 0; k < mods.size(); ++k) np.words.push_back(DescribingWord{"", true});
      append(np.modifiers, mods);
      append(np.negated, neg);
    } else if (is(Kind::kDescriptor) || is(Kind::kTone) || is(Kind::kNon)) {
      for (const auto& r : run) np.words.push_back(DescribingWord{r.surface, false});
      run.clear();
      np.words.push_back(DescribingWord{peek().surface, false});
      advance();
    } else {
      run.push_back(Noun{peek().surface, peek().canon, peek().plural, is(Kind::kGeneric)});
      advance();
    }
    any = true;
  }
  for (std::size_t k = 0; k < run.size(); ++k) {
    np.noun += (k ? " " : "") + run[k].surface;
    np.category += (k ? " " : "") + (k + 1 == run.size() ? run[k].canon : run[k].surface);
  }
  // "objects", "things" name no category.
  if (run.size() == 1 && run[0].generic) np.category.clear();
  for (auto& ch : np.category) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  np.plural = !run.empty() && run.back().plural;
  return any;
}

// "cups with lids", "a box of tissues": the rest of the description, as said.
void Grammar::noun_tail(ObjectPhrase& np) {
  const std::size_t save = i_;
  if (!(is(Kind::kWith) || is(Kind::kOf))) return;
  std::string tail = peek().text;
  advance();
  while (is(Kind::kDet)) {
    tail += " " + peek().text;
    advance();
  }
  bool any = false;
  while (!at_end() && is_object_word(peek().kind)) {
    tail += " " + peek().surface;
    advance();
    any = true;
  }
  if (!any) {
    i_ = save;
    return;
  }
  np.tail = std::move(tail);
}

// "two red cups": a goal state places every object that matches; it has no count to keep.
bool Grammar::counted_objects() {
  if (!is(Kind::kNumber) || !is_object_word(peek(1).kind)) return false;
  const std::size_t start = i_;
  advance();
  noun_phrase_words();
  const std::string said = span_text(start, i_);
  fail("did not understand \"" + said +
       "\": a goal state places every object that matches and cannot count them (say \"the " +
       span_text(start + 1, i_) + "\")");
  return true;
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
  while (is(Kind::kDet) || is(Kind::kOf)) {
    np.determiner = np.determiner || is(Kind::kDet);
    advance();
  }
  if (counted_objects()) return std::nullopt;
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
  bool any = describing_words(np);
  if (np.noun.empty() && accept(Kind::kOnes)) {
    any = true;  // "the red ones": the noun is borrowed later
    np.plural = true;
  }
  if (!np.noun.empty()) noun_tail(np);
  if (np.scope == Scope::kRest) accept(Kind::kElse);
  post_modifiers(np);
  if (!any && !core_optional) {
    i_ = save;
    return std::nullopt;
  }
  return np;
}

// The words after "that are": "small", "striped", "small, red and plastic".
bool Grammar::that_are_words(std::vector<Modifier>& mods, std::vector<Modifier>& neg) {
  auto one = [&] {
    if (modifiers(mods, neg)) return true;
    if (!is(Kind::kDescriptor)) return false;
    mods.push_back(Modifier{ModifierKind::kDescriptor, peek().surface, peek().text});
    advance();
    return true;
  };
  if (!one()) return false;
  while (true) {
    const std::size_t save = i_;
    const bool comma = accept(Kind::kComma);
    if (!(accept(Kind::kAnd) || comma) || !one()) {
      i_ = save;
      return true;
    }
  }
}

// "made of metal", "that are not red", "which are small", "that are striped".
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
      if (!that_are_words(m, n)) {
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

}  // namespace grasp::planner::rules
