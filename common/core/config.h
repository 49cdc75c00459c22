#pragma once
// Service configs are protobuf messages read from text format, then overridden from the command
// line with `--set field.path=value`. Every error names the file, the line and the field, so a
// user can fix a config without reading code (STYLE 4).
#include <string>
#include <vector>

#include <google/protobuf/message.h>
#include <google/protobuf/text_format.h>

namespace mnemo {

struct ConfigError {
  std::string file;     ///< the config file, or "--set" for a command-line override
  int line = 0;         ///< 1-based; 0 when not known (a default value, an override)
  int column = 0;       ///< 1-based; 0 when not known
  std::string field;    ///< dotted path, e.g. "service.dds.domain_id"; may be empty
  std::string message;

  /// "file:line:column: field: message" with the unknown parts left out.
  std::string ToString() const;
};

class ConfigLoader {
 public:
  /// Parses `path` into `config` (which keeps its defaults for unset fields), then applies each
  /// override "a.b.c=value" in order. An empty path reads no file. False and `error` filled on the
  /// first problem; `config` is then unspecified.
  bool Load(const std::string& path, const std::vector<std::string>& overrides,
            google::protobuf::Message* config, ConfigError* error);

  /// An error about `field_path` (as set in the loaded file or by an override), for validation
  /// done after Load(): the line is where the file set it, or 0 when it came from elsewhere.
  ConfigError ErrorAt(const google::protobuf::Message& config, const std::string& field_path,
                      const std::string& message) const;

 private:
  std::string path_;
  std::vector<std::string> overridden_;  // field paths set by --set, newest last
  google::protobuf::TextFormat::ParseInfoTree tree_;
};

/// Applies "a.b.c=value" to `config`. Strings need no quotes; enums take their value names;
/// repeated fields get the value appended. False with `error` on an unknown field or bad value.
bool ApplyOverride(const std::string& assignment, google::protobuf::Message* config,
                   std::string* field_path, std::string* error);

}  // namespace mnemo
