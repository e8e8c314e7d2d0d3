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

}  // namespace p4d
