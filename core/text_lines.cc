#include "core/text_lines.h"

#include <algorithm>
#include <cstdlib>
#include <sstream>

#include "core/atomic_file.h"
#include "core/error.h"

namespace p4d {

void ForEachDataLine(const std::string& path, const std::function<void(int, const std::string&)>& handle) {
  std::istringstream in(ReadFileToString(path));
  std::string line;
  int line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    const size_t hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    if (line.find_first_not_of(" \t\r,") == std::string::npos) continue;
    handle(line_number, line);
  }
}

std::vector<double> ParseNumbers(const std::string& path, int line_number, const std::string& line) {
  std::string text = line;
  std::replace(text.begin(), text.end(), ',', ' ');
  std::istringstream stream(text);
  std::vector<double> values;
  std::string token;
  while (stream >> token) {
    char* end = nullptr;
    const double value = std::strtod(token.c_str(), &end);
    if (end == token.c_str() || *end != '\0') {
      throw InputError(path, "line " + std::to_string(line_number), "numbers", "'" + token + "'");
    }
    values.push_back(value);
  }
  return values;
}

std::string Trim(const std::string& text) {
  const size_t a = text.find_first_not_of(" \t\r"), b = text.find_last_not_of(" \t\r");
  return a == std::string::npos ? "" : text.substr(a, b - a + 1);
}

size_t EditDistance(const std::string& a, const std::string& b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diagonal = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t above = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = above;
    }
  }
  return row[b.size()];
}

std::string Closest(const std::string& name, const std::vector<std::string>& candidates) {
  std::string closest;
  size_t best = std::string::npos;
  for (const std::string& candidate : candidates) {
    const size_t d = EditDistance(candidate, name);
    if (d < best) best = d, closest = candidate;
  }
  return closest;
}

}  // namespace p4d
