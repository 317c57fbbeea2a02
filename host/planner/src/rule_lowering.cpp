// The rule lowering: shelf terms -> shelf masks over the workspace, destinations -> regions,
// object phrases -> groups (borrowed nouns, detector queries, attributes, exclusions, "the rest").
#include "rule_lowering.hpp"

#include <algorithm>
#include <cstdint>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "grasp/planner/workspace.hpp"

namespace grasp::planner::rules {
namespace {

Error invalid(std::string message) { return make_error(ErrorCode::kInvalidArgument, std::move(message)); }

// The workspace's shelves as bits: bit i = shelf i, 0 = top.
class ShelfMasks {
 public:
  explicit ShelfMasks(const WorkspaceLayout& layout)
      : n_(static_cast<int>(std::min(layout.shelves.size(), kMaxShelvesInMask))) {}

  int count() const { return n_; }
  std::uint32_t all() const { return n_ >= 32 ? 0xFFFFFFFFu : ((1u << n_) - 1u); }
  static std::uint32_t bit(int index) { return 1u << index; }

  Result<std::uint32_t> of(const ShelfTerm& t) const {
    using K = ShelfTerm::Kind;
    switch (t.kind) {
      case K::kAll:
        return all();
      case K::kTop:
        return bit(0);
      case K::kBottom:
        return bit(n_ - 1);
      case K::kMiddle:
        if (n_ % 2 == 0) return invalid("\"" + t.said + "\" is ambiguous: the workspace has " + shelves_text());
        return bit(n_ / 2);
      case K::kAllButBottom:
        return all() & ~bit(n_ - 1);
      case K::kAllButTop:
        return all() & ~bit(0);
      case K::kFromTop:
        return index(t.count - 1, t.said);
      case K::kFromBottom:
        return index(n_ - t.count, t.said);
      case K::kTopCount:
        return first(t.count, true, t.said);
      case K::kBottomCount:
        return first(t.count, false, t.said);
    }
    return all();
  }

  std::string shelves_text() const { return std::to_string(n_) + " shelves"; }

 private:
  Result<std::uint32_t> index(int index_from_top, const std::string& said) const {
    if (index_from_top < 0 || index_from_top >= n_) {
      return invalid("there is no " + said + ": the workspace has " + shelves_text());
    }
    return bit(index_from_top);
  }

  Result<std::uint32_t> first(int n, bool from_top, const std::string& said) const {
    if (n < 1 || n > n_) return invalid("cannot use \"" + said + "\": the workspace has " + shelves_text());
    std::uint32_t m = 0;
    for (int k = 0; k < n; ++k) m |= bit(from_top ? k : n_ - 1 - k);
    return m;
  }

  int n_;
};

Result<Place> to_place(const Destination& d, const ShelfMasks& masks) {
  Place p;
  p.column = d.column;
  p.half = d.half;
  p.corner = d.corner;
  for (const auto& t : d.shelves) {
    auto m = masks.of(t);
    if (!m.ok()) return m.error();
    p.shelves |= *m;
  }
  return p;
}

using ClausePlaces = std::vector<std::vector<Place>>;

Result<ClausePlaces> to_places(const std::vector<Clause>& clauses, const ShelfMasks& masks) {
  ClausePlaces out;
  for (const auto& c : clauses) {
    auto& places = out.emplace_back();
    for (const auto& d : c.destinations) {
      auto p = to_place(d, masks);
      if (!p.ok()) return p.error();
      places.push_back(*p);
    }
  }
  return out;
}

// A place with no shelf (a bare "the middle") means the middle shelf when the instruction
// also says a bare "top" or "bottom" ("red at the top, green in the middle"), the centre
// column when it says a bare "left" or "right"; with neither (or both) it is refused as ambiguous.
Status resolve_bare_middle(const std::vector<Clause>& clauses, ClausePlaces& places, const ShelfMasks& masks) {
  bool saw_vertical = false;
  bool saw_horizontal = false;
  for (const auto& c : clauses) {
    for (const auto& d : c.destinations) {
      saw_vertical = saw_vertical || d.bare_vertical;
      saw_horizontal = saw_horizontal || d.bare_side;
    }
  }
  for (std::size_t ci = 0; ci < clauses.size(); ++ci) {
    for (auto& p : places[ci]) {
      if (p.shelves != 0 || p.half != VerticalHalf::kNone) continue;
      if (saw_vertical == saw_horizontal) {
        return invalid("\"the middle\" is ambiguous in \"" + clauses[ci].text +
                       "\": say \"the middle shelf\" or \"the centre of the shelf\"");
      }
      if (saw_vertical) {
        if (masks.count() % 2 == 0)
          return invalid("\"the middle\" is ambiguous: the workspace has " + masks.shelves_text());
        p.shelves = ShelfMasks::bit(masks.count() / 2);
        p.column = Column::kAll;
      } else {
        p.shelves = masks.all();
      }
    }
  }
  return {};
}

// ---- from phrases to groups ----

struct Phrase {
  std::string query;
  Attributes attributes;
};

int modifier_rank(ModifierKind k) {
  switch (k) {
    case ModifierKind::kDescriptor:
      return -1;
    case ModifierKind::kSize:
      return 0;
    case ModifierKind::kShape:
      return 1;
    case ModifierKind::kColour:
      return 2;
    case ModifierKind::kMaterial:
      return 3;
  }
  return 4;
}

void add_unique(std::vector<std::string>& v, const std::string& w) {
  if (std::find(v.begin(), v.end(), w) == v.end()) v.push_back(w);
}

// The attribute list a modifier's canonical word goes to; none for a descriptor.
std::vector<std::string>* attribute_list(Attributes& a, ModifierKind k) {
  switch (k) {
    case ModifierKind::kSize:
      return &a.sizes;
    case ModifierKind::kShape:
      return &a.shapes;
    case ModifierKind::kColour:
      return &a.colours;
    case ModifierKind::kMaterial:
      return &a.materials;
    case ModifierKind::kDescriptor:
      break;
  }
  return nullptr;
}

// The words before the noun: those said before it in their order ("brown rectangular"), then
// each modifier said after it or borrowed, put before the first said modifier of a later kind
// ("red plastic cups that are small" -> "small red plastic").
std::string describe(const std::vector<DescribingWord>& words, const std::vector<Modifier>& mods) {
  struct Slot {
    std::string surface;
    int rank;  // INT_MAX: not a modifier
  };
  std::vector<Slot> slots;
  std::size_t next = 0;
  for (const auto& w : words) {
    if (!w.modifier) {
      slots.push_back(Slot{w.surface, std::numeric_limits<int>::max()});
    } else if (next < mods.size()) {
      slots.push_back(Slot{mods[next].surface, modifier_rank(mods[next].kind)});
      ++next;
    }
  }
  std::vector<Modifier> later(mods.begin() + static_cast<std::ptrdiff_t>(next), mods.end());
  std::stable_sort(later.begin(), later.end(),
                   [](const Modifier& a, const Modifier& b) { return modifier_rank(a.kind) < modifier_rank(b.kind); });
  for (const auto& m : later) {
    const int rank = modifier_rank(m.kind);
    auto at = std::find_if(slots.begin(), slots.end(),
                           [&](const Slot& s) { return s.rank != std::numeric_limits<int>::max() && s.rank > rank; });
    slots.insert(at, Slot{m.surface, rank});
  }
  std::string out;
  for (const auto& s : slots) out += s.surface + " ";
  return out;
}

// A noun-less phrase borrows the donor's noun and its modifiers of kinds the phrase lacks.
// The query keeps the words as said ("shiny metal spoon", "black and yellow screwdriver",
// "brown rectangular prism").
Phrase make_phrase(std::vector<Modifier> mods, const ObjectPhrase& np, const ObjectPhrase* donor) {
  std::string noun = np.noun;
  std::string category = np.category;
  std::string tail = np.tail;
  if (noun.empty() && donor) {
    noun = donor->noun;
    category = donor->category;
    if (tail.empty()) tail = donor->tail;
    for (const auto& m : donor->modifiers) {
      const bool kind_present =
          std::any_of(mods.begin(), mods.end(), [&](const Modifier& x) { return x.kind == m.kind; });
      if (!kind_present) mods.push_back(m);
    }
  }
  if (noun.empty()) noun = "objects";
  Phrase p;
  p.query = describe(np.words, mods);
  for (const auto& m : mods) {
    if (auto* list = attribute_list(p.attributes, m.kind)) add_unique(*list, m.canon);
  }
  p.query += noun;
  if (!tail.empty()) p.query += " " + tail;
  if (!category.empty()) add_unique(p.attributes.categories, category);
  return p;
}

bool lends_noun(const ObjectPhrase& o) { return !o.noun.empty() && o.scope != Scope::kRest; }

// Ellipsis: "red and blue cups" -> the noun of the next phrase of the clause that has one,
// else the previous one, else the previous clauses' ("the red blocks on the left, the green
// ones on the right"), else the header's. "The rest" borrows only from a header.
const ObjectPhrase* find_donor(const ParsedInstruction& parsed, std::size_t ci, std::size_t k) {
  const auto& objects = parsed.clauses[ci].objects;
  const ObjectPhrase& np = objects[k];
  const ObjectPhrase* header = parsed.header ? &*parsed.header : nullptr;
  if (!np.noun.empty() || np.scope == Scope::kEverything) return nullptr;
  if (np.scope == Scope::kRest) return header;
  for (std::size_t j = k + 1; j < objects.size(); ++j) {
    if (lends_noun(objects[j])) return &objects[j];
  }
  for (std::size_t j = k; j-- > 0;) {
    if (lends_noun(objects[j])) return &objects[j];
  }
  for (std::size_t c = ci; c-- > 0;) {
    const auto& earlier = parsed.clauses[c].objects;
    for (std::size_t j = earlier.size(); j-- > 0;) {
      if (lends_noun(earlier[j])) return &earlier[j];
    }
  }
  return header;
}

Group make_group(const ObjectPhrase& np, const ObjectPhrase* donor, const Region& region) {
  Phrase ph = np.scope == Scope::kEverything ? Phrase{"objects", {}} : make_phrase(np.modifiers, np, donor);
  Group g;
  g.query = ph.query;
  g.attributes = ph.attributes;
  g.region = region;
  // Exclusions borrow this group's noun: "cups except the red ones" -> "red cups".
  ObjectPhrase head;
  head.noun = np.noun.empty() && donor ? donor->noun : np.noun;
  head.category = np.noun.empty() && donor ? donor->category : np.category;
  head.tail = np.noun.empty() && donor ? donor->tail : np.tail;
  for (const auto& ex : np.excluded) add_unique(g.exclude, make_phrase(ex.modifiers, ex, &head).query);
  for (const auto& m : np.negated) add_unique(g.exclude, make_phrase({m}, head, nullptr).query);
  return g;
}

// What goal_state_from_json would refuse: an overlong description or attribute list.
Status check_sizes(const Group& g) {
  auto too_long = [](const std::string& text) { return text.size() > kMaxTextChars; };
  if (too_long(g.query) || std::any_of(g.exclude.begin(), g.exclude.end(), too_long)) {
    return invalid("the object description \"" + g.query.substr(0, 60) + "...\" is too long: at most " +
                   std::to_string(kMaxTextChars) + " characters");
  }
  const Attributes& a = g.attributes;
  for (const auto* list : {&a.colours, &a.materials, &a.shapes, &a.sizes, &a.categories}) {
    if (list->size() > kMaxWordsPerList || std::any_of(list->begin(), list->end(), too_long)) {
      return make_error(ErrorCode::kTooLarge, "\"" + g.query.substr(0, 60) +
                                                  "\" has too many attribute words: at most " +
                                                  std::to_string(kMaxWordsPerList) + " of each kind");
    }
  }
  return {};
}

// Appends the groups of every clause; is_rest[i] says whether group i is "the rest".
Status add_groups(const ParsedInstruction& parsed, const WorkspaceLayout& layout, const ClausePlaces& places,
                  GoalState& goal, std::vector<bool>& is_rest) {
  for (std::size_t ci = 0; ci < parsed.clauses.size(); ++ci) {
    const Region region = make_region(layout, places[ci]);
    const auto& objects = parsed.clauses[ci].objects;
    for (std::size_t k = 0; k < objects.size(); ++k) {
      Group g = make_group(objects[k], find_donor(parsed, ci, k), region);
      if (auto st = check_sizes(g); !st.ok()) return st;
      // The same phrase twice: fine if it goes to the same place, an error otherwise.
      auto dup =
          std::find_if(goal.groups.begin(), goal.groups.end(), [&](const Group& o) { return o.query == g.query; });
      if (dup != goal.groups.end()) {
        if (dup->region == g.region && dup->exclude == g.exclude) continue;
        return invalid("\"" + g.query + "\" is given two places: " + dup->region.name + " and " + g.region.name);
      }
      if (goal.groups.size() >= kMaxGroups) {
        return make_error(ErrorCode::kTooLarge, "too many groups: at most " + std::to_string(kMaxGroups));
      }
      goal.groups.push_back(std::move(g));
      is_rest.push_back(objects[k].scope == Scope::kRest);
    }
  }
  return {};
}

// "the rest" / "everything else": the objects no other group claims.
Status exclude_claimed(GoalState& goal, const std::vector<bool>& is_rest) {
  std::vector<std::string> claimed;
  for (std::size_t k = 0; k < goal.groups.size(); ++k) {
    if (!is_rest[k]) claimed.push_back(goal.groups[k].query);
  }
  for (std::size_t k = 0; k < goal.groups.size(); ++k) {
    if (!is_rest[k]) continue;
    if (claimed.empty()) return invalid("\"the rest\" / \"everything else\" needs another group to be the rest of");
    std::vector<std::string> ex = claimed;
    for (const auto& e : goal.groups[k].exclude) add_unique(ex, e);
    goal.groups[k].exclude = std::move(ex);
  }
  for (const auto& g : goal.groups) {
    if (g.exclude.size() > kMaxWordsPerList) {
      return make_error(ErrorCode::kTooLarge,
                        "\"" + g.query + "\" excludes too many groups: at most " + std::to_string(kMaxWordsPerList));
    }
  }
  return {};
}

}  // namespace

Status check_layout(const WorkspaceLayout& layout) {
  if (layout.shelves.empty()) return invalid("workspace.shelves: no shelves configured");
  return {};
}

Result<GoalState> lower_instruction(const ParsedInstruction& parsed, const WorkspaceLayout& layout) {
  if (auto st = check_layout(layout); !st.ok()) return st.error();
  const ShelfMasks masks(layout);
  if (parsed.error) {
    for (const auto& d : parsed.destinations_read) {
      if (auto p = to_place(d, masks); !p.ok()) return p.error();
    }
    return *parsed.error;
  }
  auto places = to_places(parsed.clauses, masks);
  if (!places.ok()) return places.error();
  if (auto st = resolve_bare_middle(parsed.clauses, *places, masks); !st.ok()) return st.error();
  if (parsed.clauses.empty()) {
    if (parsed.header) return invalid("\"" + parsed.instruction + "\" says what to sort but not where each group goes");
    return invalid("empty instruction: nothing to place");
  }
  GoalState goal;
  goal.instruction = parsed.instruction;
  goal.workspace = layout;
  std::vector<bool> is_rest;
  if (auto st = add_groups(parsed, layout, *places, goal, is_rest); !st.ok()) return st.error();
  if (auto st = exclude_claimed(goal, is_rest); !st.ok()) return st.error();
  return goal;
}

}  // namespace grasp::planner::rules
