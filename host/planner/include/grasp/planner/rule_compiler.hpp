#pragma once
// The embedded rule compiler: instruction -> goal state, offline and deterministic.
// Two pure passes: rule_parser.hpp reads the words into clauses (object phrases,
// destinations; the grammar is there), and the lowering maps them onto the workspace.
//
// Each noun phrase becomes one group whose query is the object's words as said ("small red
// plastic cups", "bubble wrap", "black and yellow screwdriver"); "red and blue cups" becomes
// two groups. The object words are open: a word the lexicon does not know is part of the
// query. Refused, naming what is missing: no object, no destination, not a placement request,
// and structure the grammar does not cover (quoted); nothing is dropped.

#include <string>
#include <string_view>
#include <vector>

#include "grasp/proto/goal.hpp"

namespace grasp::planner {

struct CompilerOptions {
  // Extra category nouns (singular, lowercase) accepted besides the built-in lexicon.
  std::vector<std::string> extra_categories;
};

Result<GoalState> compile_instruction(std::string_view instruction, const WorkspaceLayout& layout,
                                      const CompilerOptions& options = {});

// The built-in vocabulary by kind (the word lists of src/lexicon.cpp, canonical forms).
struct Vocabulary {
  std::vector<std::string> colours, materials, shapes, sizes, categories;
};
const Vocabulary& vocabulary();

}  // namespace grasp::planner
