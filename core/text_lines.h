// Line-oriented text files with '#' comments (pose files, timestamp files, TUM lists).
#pragma once

#include <functional>
#include <string>
#include <vector>

namespace p4d {

// Calls `handle(line_number, line)` for every line of `path` that has content once its '#' comment is removed
// (line numbers count from 1 and include comment and blank lines, for error messages). Throws InputError when the
// file cannot be read.
void ForEachDataLine(const std::string& path, const std::function<void(int, const std::string&)>& handle);

// The numbers of one data line, separated by commas and/or white space. Throws
// InputError("<path>: line <n>: expected numbers, found '<token>'") for anything else.
std::vector<double> ParseNumbers(const std::string& path, int line_number, const std::string& line);

// `text` without leading and trailing blanks (spaces, tabs, carriage returns).
std::string Trim(const std::string& text);

// The Levenshtein distance between `a` and `b` (insertions, deletions and substitutions of one byte).
size_t EditDistance(const std::string& a, const std::string& b);

// The one of `candidates` closest to `name` by EditDistance (the first of equals); "" when there are none.
std::string Closest(const std::string& name, const std::vector<std::string>& candidates);

}  // namespace p4d
