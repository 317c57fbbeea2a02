// The embedded rule compiler: the parser (words -> clauses) composed with the lowering
// (clauses + workspace -> GoalState).
#include "grasp/planner/rule_compiler.hpp"

#include "grasp/planner/rule_parser.hpp"
#include "lexicon.hpp"
#include "rule_lowering.hpp"

namespace grasp::planner {

Result<GoalState> compile_instruction(std::string_view instruction, const WorkspaceLayout& layout,
                                      const CompilerOptions& options) {
  // An overlong instruction is refused before a bad layout, a bad layout before any word.
  if (auto st = rules::check_instruction_length(instruction); !st.ok()) return st.error();
  if (auto st = rules::check_layout(layout); !st.ok()) return st.error();
  const rules::ParsedInstruction parsed = rules::parse_instruction(instruction, {options.extra_categories});
  auto goal = rules::lower_instruction(parsed, layout);
  // The words of a description come through as they were typed; the wire bounds the query they make.
  if (goal.ok()) {
    if (Status st = check_label_limits(*goal); !st) return st.error();
  }
  return goal;
}

const Vocabulary& vocabulary() {
  using lex::Kind;
  static const Vocabulary v{lex::words_of(Kind::kColour), lex::words_of(Kind::kMaterial), lex::words_of(Kind::kShape),
                            lex::words_of(Kind::kSize), lex::words_of(Kind::kCategory)};
  return v;
}

}  // namespace grasp::planner
