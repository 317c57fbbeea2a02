#pragma once
// The tests' short notation for where a group goes, so an expectation says what a place means
// rather than its numbers: shelves "T", "M", "B" (any combination, "*" = all), or "^" / "v"
// for the top / bottom half of the unit; then "|" and the column: A all, L left, R right,
// C centre, H left half, J right half. Several places join with "+": "T|L+B|R".
// Assumes the default three-shelf workspace.

#include <cstdint>
#include <string>
#include <vector>

#include "grasp/planner/workspace.hpp"

namespace grasp::planner::cases {

inline std::uint32_t shelves_of(const std::string& s) {
  std::uint32_t m = 0;
  for (char c : s) {
    if (c == 'T') m |= 1u;
    if (c == 'M') m |= 2u;
    if (c == 'B') m |= 4u;
    if (c == '*') m |= 7u;
  }
  return m;
}

inline Column column_of(char c) {
  switch (c) {
    case 'L':
      return Column::kLeft;
    case 'R':
      return Column::kRight;
    case 'C':
      return Column::kCentre;
    case 'H':
      return Column::kLeftHalf;
    case 'J':
      return Column::kRightHalf;
    default:
      return Column::kAll;
  }
}

// "T|L+B|R" -> the places it denotes.
inline std::vector<Place> places_of(const std::string& where) {
  std::vector<Place> out;
  std::size_t start = 0;
  while (start <= where.size()) {
    const auto plus = where.find('+', start);
    const std::string part = where.substr(start, plus == std::string::npos ? std::string::npos : plus - start);
    const auto bar = part.find('|');
    Place p;
    const std::string rows = part.substr(0, bar);
    if (rows == "^")
      p.half = VerticalHalf::kTop;
    else if (rows == "v")
      p.half = VerticalHalf::kBottom;
    else
      p.shelves = shelves_of(rows);
    p.column = bar == std::string::npos || bar + 1 >= part.size() ? Column::kAll : column_of(part[bar + 1]);
    out.push_back(p);
    if (plus == std::string::npos) break;
    start = plus + 1;
  }
  return out;
}

}  // namespace grasp::planner::cases
