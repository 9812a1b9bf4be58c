#pragma once
// Reading a text file line by line, numbered for messages ("file:line").

#include <algorithm>
#include <string_view>

namespace facefit {

// Calls `visit(line_number, line)` for every line of `text`: numbered from 1, without its '\n'
// (a '\r' before it stays), the last one also when the text does not end in '\n'.
template <typename Visit>
void ForEachLine(std::string_view text, Visit visit) {
  size_t pos = 0;
  int line_number = 0;
  while (pos < text.size()) {
    const size_t end = std::min(text.find('\n', pos), text.size());
    visit(++line_number, text.substr(pos, end - pos));
    pos = end + 1;
  }
}

}  // namespace facefit
