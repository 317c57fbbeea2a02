#pragma once
// The embedded rule compiler: instruction -> goal state, offline and deterministic.
// A tokenizer over a fixed lexicon feeds a small recursive-descent parser:
//
//   instruction := [header] clause { separator clause }
//   header      := sort-verb targets [by colour|material|...] (":" | ",")   -- supplies the
//                  noun for noun-less groups later ("sort the cups by colour: red on top, ...")
//   clause      := [verb] targets [go|should be|...] places
//                | places [","] [verb] targets
//   targets     := np { (and | or | ",") np } [ (except | but not | other than) np { ... } ]
//   np          := [det] { [non] modifier } [noun] [made of material | that are [not] modifier...]
//                | the rest [of np] | everything [else] | the other/remaining np
//   places      := place { (and | ",") place }
//   place       := [prep] [the] ( shelf-ref [[on the] side] | side [of the shelf-ref]
//                                | corner | half [of the shelf-ref] )
//
// Each noun phrase becomes one group whose query is a natural detector phrase
// ("small red plastic cups"); "red and blue cups" becomes two groups. Anything the lexicon
// or grammar does not cover is an error that quotes the words; nothing is dropped.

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

// The built-in vocabulary by kind, for the README and for the LLM's system prompt.
struct Vocabulary {
  std::vector<std::string> colours, materials, shapes, sizes, categories;
};
const Vocabulary& vocabulary();

}  // namespace grasp::planner
