// The rule parser: destinations ("on the left side of the bottom two shelves") and shelf
// references. Shelves stay words (ShelfTerm); rule_lowering.cpp maps them onto the workspace.
#include <string>
#include <utility>

#include "rule_grammar.hpp"

namespace grasp::planner::rules {
namespace {

std::string ordinal_word(int n) {
  static const char* const kWords[] = {"zeroth", "first", "second", "third", "fourth", "fifth", "sixth"};
  if (n >= 0 && n <= 6) return kWords[n];
  return std::to_string(n) + "th";
}

ShelfTerm term(ShelfTerm::Kind kind, int count = 0, std::string said = {}) {
  return ShelfTerm{kind, count, std::move(said)};
}

bool is_shelf_adjective(lex::Kind k) {
  using lex::Kind;
  return k == Kind::kTop || k == Kind::kBottom || k == Kind::kLast || k == Kind::kUpper || k == Kind::kLower ||
         k == Kind::kMiddle || k == Kind::kCentre || k == Kind::kOrdinal;
}

}  // namespace

bool Grammar::place_list(std::vector<Destination>& out) {
  auto first = place();
  if (!first) return false;
  out.push_back(std::move(*first));
  while (true) {
    const std::size_t save = i_;
    bool sep = accept(Kind::kComma);
    if (accept(Kind::kAnd) || accept(Kind::kOr)) sep = true;
    if (!sep) break;
    auto next = place();
    if (!next) {
      i_ = save;
      if (error_) return false;
      break;
    }
    out.push_back(std::move(*next));
  }
  return true;
}

std::optional<Destination> Grammar::place() {
  const std::size_t start = i_;
  auto d = place_words();
  if (d) {
    d->text = span_text(start, i_);
    read_.push_back(*d);
  }
  return d;
}

std::optional<Destination> Grammar::place_words() {
  const std::size_t save = i_;
  while (accept(Kind::kPrep)) {
  }
  skip(Kind::kDet);
  const bool top = is(Kind::kTop) || is(Kind::kUpper);
  const bool vertical = top || is(Kind::kBottom) || is(Kind::kLower);
  // Corners: "top left corner", "bottom-right".
  if (vertical && (is(Kind::kLeft, 1) || is(Kind::kRight, 1))) {
    advance();
    bool corner = false;
    auto col = column_words(corner);
    unit_suffix();
    Destination d;
    d.shelves = {term(top ? ShelfTerm::Kind::kTop : ShelfTerm::Kind::kBottom)};
    d.column = *col;
    d.corner = true;
    return d;
  }
  // Vertical halves of the unit: "top half", "the lower half of the shelf".
  if (vertical && is(Kind::kHalf, 1)) {
    advance(2);
    unit_suffix();
    Destination d;
    d.half = top ? VerticalHalf::kTop : VerticalHalf::kBottom;
    return d;
  }
  // Shelf first, then an optional side: "the top shelf, on the left".
  if (auto ref = shelf_ref()) {
    Destination d;
    d.shelves = std::move(ref->terms);
    d.bare_vertical = ref->bare;
    const std::size_t s2 = i_;
    accept(Kind::kComma);
    while (accept(Kind::kPrep)) {
    }
    skip(Kind::kDet);
    bool corner = false;
    if (auto col = column_words(corner)) {
      d.column = *col;
      d.corner = corner;
    } else {
      i_ = s2;
    }
    return d;
  }
  if (error_) return std::nullopt;
  if (auto d = side_first_place()) return d;
  i_ = save;
  return std::nullopt;
}

// Side first, then an optional shelf: "the left half of the bottom two shelves".
std::optional<Destination> Grammar::side_first_place() {
  bool corner = false;
  said_middle_ = false;
  auto col = column_words(corner);
  if (!col) return std::nullopt;
  const bool bare_middle = said_middle_ && *col == Column::kCentre;
  Destination d;
  d.column = *col;
  d.corner = corner;
  d.shelves = {term(ShelfTerm::Kind::kAll)};
  const std::size_t s2 = i_;
  if (accept(Kind::kOf) || accept(Kind::kPrep)) {
    skip(Kind::kDet);
    if (auto ref = shelf_ref()) {
      d.shelves = std::move(ref->terms);
      d.bare_vertical = ref->bare;
      return d;
    }
    if (error_) return std::nullopt;
  }
  i_ = s2;
  unit_suffix();
  if (bare_middle) {
    d.shelves.clear();  // shelf or column: the lowering decides once the whole instruction is read
  } else if (d.column != Column::kCentre) {
    d.bare_side = true;
  }
  return d;
}

// "... of the shelf", "... of the shelf unit": the whole unit.
void Grammar::unit_suffix() {
  const std::size_t save = i_;
  if (accept(Kind::kOf) || accept(Kind::kPrep)) {
    skip(Kind::kDet);
    bool any = false;
    while (accept(Kind::kShelf) || accept(Kind::kUnit)) any = true;
    if (any) return;
  }
  i_ = save;
}

// left/right/centre [hand] [side|half|corner] -> column; sets corner.
std::optional<Column> Grammar::column_words(bool& corner) {
  const std::size_t save = i_;
  accept(Kind::kFar);
  Column c;
  if (accept(Kind::kLeft)) {
    c = Column::kLeft;
  } else if (accept(Kind::kRight)) {
    c = Column::kRight;
  } else if (accept(Kind::kCentre)) {
    c = Column::kCentre;
  } else if (accept(Kind::kMiddle)) {
    c = Column::kCentre;
    said_middle_ = true;
  } else {
    i_ = save;
    return std::nullopt;
  }
  accept(Kind::kHand);
  while (true) {
    if (accept(Kind::kSide)) continue;
    if (accept(Kind::kCorner)) {
      corner = true;
      continue;
    }
    if (accept(Kind::kHalf)) {
      if (c == Column::kLeft)
        c = Column::kLeftHalf;
      else if (c == Column::kRight)
        c = Column::kRightHalf;
      continue;
    }
    break;
  }
  return c;
}

std::optional<Grammar::ShelfRef> Grammar::shelf_ref() {
  using K = ShelfTerm::Kind;
  const std::size_t save = i_;
  // "shelf 2", "shelf two" (counted from the top).
  if (is(Kind::kShelf) && is(Kind::kNumber, 1)) {
    const int v = peek(1).value;
    advance(2);
    return ShelfRef{{term(K::kFromTop, v, "shelf " + std::to_string(v))}};
  }
  // "second shelf from the bottom", "the third from the top".
  if (is(Kind::kOrdinal)) {
    const int v = peek().value;
    const std::size_t s1 = i_;
    advance();
    const bool shelf_word = accept(Kind::kShelf);
    if (accept(Kind::kFrom)) {
      skip(Kind::kDet);
      if (accept(Kind::kTop)) return ShelfRef{{term(K::kFromTop, v, ordinal_word(v) + " shelf from the top")}};
      if (accept(Kind::kBottom)) {
        return ShelfRef{{term(K::kFromBottom, v, ordinal_word(v) + " shelf from the bottom")}};
      }
      i_ = save;
      return std::nullopt;
    }
    if (shelf_word) return ShelfRef{{term(K::kFromTop, v, ordinal_word(v) + " shelf")}};
    i_ = s1;  // maybe a list: "first and second shelves"
  }
  if (auto counted = counted_shelves()) return counted;
  if (is_shelf_adjective(peek().kind)) {
    if (auto adjectives = shelf_adjectives()) return adjectives;
    if (error_) {
      i_ = save;
      return std::nullopt;
    }
  }
  // "the shelves", "all shelves", "the shelf unit": the whole unit.
  if (is(Kind::kShelf) || is(Kind::kUnit)) {
    while (accept(Kind::kShelf) || accept(Kind::kUnit)) {
    }
    return ShelfRef{{term(K::kAll)}};
  }
  i_ = save;
  return std::nullopt;
}

// "top two shelves", "the two bottom shelves", "lower two shelves".
std::optional<Grammar::ShelfRef> Grammar::counted_shelves() {
  int n = 0;
  bool from_top = true;
  auto side = [&](const Token& tk) -> bool {
    if (tk.kind == Kind::kTop || tk.kind == Kind::kUpper) return from_top = true, true;
    if (tk.kind == Kind::kBottom || tk.kind == Kind::kLower || tk.kind == Kind::kLast) return from_top = false, true;
    return false;
  };
  if (side(peek()) && is(Kind::kNumber, 1) && is(Kind::kShelf, 2)) {
    n = peek(1).value;
  } else if (is(Kind::kNumber) && side(peek(1)) && is(Kind::kShelf, 2)) {
    n = peek().value;
  } else {
    return std::nullopt;
  }
  std::string said = peek().text + " " + peek(1).text + " " + peek(2).text;
  advance(3);
  const auto kind = from_top ? ShelfTerm::Kind::kTopCount : ShelfTerm::Kind::kBottomCount;
  return ShelfRef{{term(kind, n, std::move(said))}};
}

// Adjective list: "top shelf", "top and middle shelves", "lowest shelf", "upper shelves";
// or a bare "top" / "bottom" ("on top", "at the bottom of the shelf").
std::optional<Grammar::ShelfRef> Grammar::shelf_adjectives() {
  const std::size_t save = i_;
  std::vector<std::size_t> adjs{i_};
  std::size_t k = i_ + 1;
  while (k + 1 < t_.size() && (t_[k].kind == Kind::kAnd || t_[k].kind == Kind::kComma || t_[k].kind == Kind::kOr) &&
         is_shelf_adjective(t_[k + 1].kind)) {
    adjs.push_back(k + 1);
    k += 2;
  }
  if (k < t_.size() && t_[k].kind == Kind::kShelf) {
    const bool plural = t_[k].plural;
    const bool in_list = adjs.size() > 1;
    ShelfRef ref;
    for (std::size_t a : adjs) {
      i_ = a;
      auto t = shelf_adjective(plural, in_list);
      if (!t) {
        i_ = save;
        return std::nullopt;
      }
      ref.terms.push_back(std::move(*t));
    }
    i_ = k + 1;
    accept(Kind::kUnit);
    far_ = std::max(far_, i_);
    return ref;
  }
  if (adjs.size() == 1 && (is(Kind::kTop) || is(Kind::kBottom)) && !is(Kind::kLeft, 1) && !is(Kind::kRight, 1)) {
    const bool top = is(Kind::kTop);
    advance();
    unit_suffix();
    return ShelfRef{{term(top ? ShelfTerm::Kind::kTop : ShelfTerm::Kind::kBottom)}, true};
  }
  return std::nullopt;
}

// One adjective of a shelf list, or nullopt if the token is not one.
std::optional<ShelfTerm> Grammar::shelf_adjective(bool plural_noun, bool in_list) {
  using K = ShelfTerm::Kind;
  const Token tk = peek();
  const bool plural_alone = plural_noun && !in_list;
  switch (tk.kind) {
    case Kind::kTop:
      if (plural_alone) {
        fail("\"top shelves\" is ambiguous: say how many, e.g. \"top two shelves\"");
        return std::nullopt;
      }
      return term(K::kTop);
    case Kind::kBottom:
    case Kind::kLast:
      if (plural_alone) {
        fail("\"bottom shelves\" is ambiguous: say how many, e.g. \"bottom two shelves\"");
        return std::nullopt;
      }
      return term(K::kBottom);
    case Kind::kUpper:
      // "upper shelf" is the top one; "upper shelves" are all but the bottom one.
      return term(plural_alone ? K::kAllButBottom : K::kTop);
    case Kind::kLower:
      return term(plural_alone ? K::kAllButTop : K::kBottom);
    case Kind::kMiddle:
    case Kind::kCentre:
      return term(K::kMiddle, 0, "middle shelf");
    case Kind::kOrdinal:
      return term(K::kFromTop, tk.value, ordinal_word(tk.value) + " shelf");
    default:
      return std::nullopt;
  }
}

}  // namespace grasp::planner::rules
