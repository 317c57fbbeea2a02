#pragma once
// The rule parser's recursive descent over lexicon tokens (grammar in rule_parser.hpp).
// Internal to planner/. The rules live in three files: rule_parser.cpp (instruction, clauses),
// rule_objects.cpp (object phrases) and rule_places.cpp (destinations and shelf references).
//
// Backtracking: a rule that fails restores i_ and returns false / nullopt. far_ is the
// furthest token any rule consumed, so "did not understand" can quote the word it stuck on.
// A rule that has understood its words and found them wrong (an ambiguous "top shelves")
// calls fail(); the first such error ends the parse.

#include <algorithm>
#include <cstddef>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "grasp/planner/rule_parser.hpp"
#include "lexicon.hpp"

namespace grasp::planner::rules {

class Grammar {
 public:
  explicit Grammar(std::vector<lex::Token> tokens) : t_(std::move(tokens)) {}

  // Parses the whole instruction into clauses and an optional header.
  Status parse(std::vector<Clause>& clauses, std::optional<ObjectPhrase>& header);

  // Every destination place() read, in reading order (see ParsedInstruction).
  std::vector<Destination> take_destinations_read() { return std::move(read_); }

 private:
  using Kind = lex::Kind;
  using Token = lex::Token;

  // One shelf reference: its terms, and whether it was a bare "top" / "bottom".
  struct ShelfRef {
    std::vector<ShelfTerm> terms;
    bool bare = false;
  };

  // ---- token access ----
  bool at_end() const { return i_ >= t_.size(); }
  const Token& peek(std::size_t k = 0) const {
    static const Token kEnd{"", "", Kind::kStop, "", 0, false};
    return i_ + k < t_.size() ? t_[i_ + k] : kEnd;
  }
  bool is(Kind k, std::size_t ahead = 0) const { return i_ + ahead < t_.size() && t_[i_ + ahead].kind == k; }
  void advance(std::size_t n = 1) {
    i_ += n;
    far_ = std::max(far_, i_);
  }
  bool accept(Kind k) {
    if (!is(k)) return false;
    advance();
    return true;
  }
  bool accept_text(const char* w) {
    if (at_end() || t_[i_].text != w) return false;
    advance();
    return true;
  }
  void skip(Kind k) {
    while (accept(k)) {
    }
  }
  static bool is_separator(Kind k) {
    return k == Kind::kComma || k == Kind::kStop || k == Kind::kColon || k == Kind::kAnd || k == Kind::kThen ||
           k == Kind::kBut;
  }
  // Tokens [a, b) as text: words joined by spaces, punctuation attached.
  std::string span_text(std::size_t a, std::size_t b) const;

  // ---- errors ----
  Status not_understood(std::size_t clause_start) const;
  void fail(std::string message) {
    if (!error_) error_ = make_error(ErrorCode::kInvalidArgument, std::move(message));
  }

  // ---- instruction, clauses (rule_parser.cpp) ----
  void skip_separators();
  void skip_lead();
  bool clause(Clause& c, std::optional<ObjectPhrase>& header);
  bool verb_clause(Clause& c, std::optional<ObjectPhrase>& header);
  bool objects_without_place(const std::vector<ObjectPhrase>& objects);
  bool no_object(std::size_t verb_end);
  bool header_tail();
  void fillers();
  std::size_t clause_end() const;

  // ---- object phrases (rule_objects.cpp) ----
  bool targets(std::vector<ObjectPhrase>& out);
  bool exclusions(std::vector<ObjectPhrase>& out);
  bool modifiers(std::vector<Modifier>& mods, std::vector<Modifier>& neg);
  bool describing_words(ObjectPhrase& np);
  void noun_tail(ObjectPhrase& np);
  bool counted_objects();
  std::optional<ObjectPhrase> noun_phrase();
  std::optional<ObjectPhrase> noun_phrase_words();
  void post_modifiers(ObjectPhrase& np);
  bool that_are_words(std::vector<Modifier>& mods, std::vector<Modifier>& neg);

  // ---- destinations (rule_places.cpp) ----
  bool place_list(std::vector<Destination>& out);
  std::optional<Destination> place();
  std::optional<Destination> place_words();
  std::optional<Destination> side_first_place();
  void unit_suffix();
  std::optional<Column> column_words(bool& corner);
  std::optional<ShelfRef> shelf_ref();
  std::optional<ShelfRef> counted_shelves();
  std::optional<ShelfRef> shelf_adjectives();
  std::optional<ShelfTerm> shelf_adjective(bool plural_noun, bool in_list);

  std::vector<Token> t_;
  std::size_t i_ = 0;
  std::size_t far_ = 0;
  std::optional<Error> error_;
  bool said_middle_ = false;       // column_words() read "middle" (not "centre")
  std::vector<Destination> read_;  // every destination place() returned
};

}  // namespace grasp::planner::rules
