#pragma once
// Line-oriented text files with '#' comments (TUM lists, prior tables): one place that opens the
// file, skips blank and comment lines, and names "path:line:" in every error.
#include <functional>
#include <string>

namespace mnemo {

/// Calls `parse(line)` for every non-blank, non-comment line. `parse` returns false with a reason
/// in `why`; the error then reads "path:line: why". False also when the file cannot be opened.
bool ForEachDataLine(const std::string& path, const std::function<bool(const std::string& line, std::string* why)>& parse,
                     std::string* error);

}  // namespace mnemo
