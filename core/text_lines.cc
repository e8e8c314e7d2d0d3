#include "core/text_lines.h"

#include <sstream>

#include "core/atomic_file.h"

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

}  // namespace p4d
