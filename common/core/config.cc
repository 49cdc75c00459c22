#include "core/config.h"

#include <fcntl.h>
#include <unistd.h>

#include <fstream>
#include <sstream>

#include <google/protobuf/descriptor.h>
#include <google/protobuf/io/tokenizer.h>

namespace mnemo {
namespace {

using google::protobuf::Descriptor;
using google::protobuf::FieldDescriptor;
using google::protobuf::Message;

class FirstErrorCollector : public google::protobuf::io::ErrorCollector {
 public:
  void AddError(int l, google::protobuf::io::ColumnNumber c, const std::string& m) override {
    if (has_error) return;
    has_error = true;
    line = l + 1;
    column = c + 1;
    message = m;
  }
  void AddWarning(int, google::protobuf::io::ColumnNumber, const std::string&) override {}
  bool has_error = false;
  int line = 0, column = 0;
  std::string message;
};

std::vector<std::string> Split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, sep)) out.push_back(item);
  return out;
}

std::string Quote(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

// Protobuf's messages name the field ("... has no field named \"x\"."); pull it out for `field`.
std::string FieldFromMessage(const std::string& message) {
  const auto pos = message.find("field named \"");
  if (pos == std::string::npos) return "";
  const auto start = pos + 13;
  const auto end = message.find('"', start);
  return end == std::string::npos ? "" : message.substr(start, end - start);
}

}  // namespace

std::string ConfigError::ToString() const {
  std::string out = file.empty() ? "config" : file;
  if (line > 0) out += ":" + std::to_string(line);
  if (line > 0 && column > 0) out += ":" + std::to_string(column);
  out += ": ";
  if (!field.empty()) out += "field '" + field + "': ";
  return out + message;
}

bool ApplyOverride(const std::string& assignment, Message* config, std::string* field_path,
                   std::string* error) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0) {
    *error = "expected field.path=value, got '" + assignment + "'";
    return false;
  }
  const std::string path = assignment.substr(0, eq);
  const std::string value = assignment.substr(eq + 1);
  *field_path = path;
  const auto parts = Split(path, '.');
  const Descriptor* desc = config->GetDescriptor();
  std::string text_open, text_close;
  for (size_t i = 0; i < parts.size(); ++i) {
    const FieldDescriptor* f = desc->FindFieldByName(parts[i]);
    if (!f) {
      *error = "no field '" + parts[i] + "' in " + desc->full_name();
      return false;
    }
    if (i + 1 < parts.size()) {
      if (f->cpp_type() != FieldDescriptor::CPPTYPE_MESSAGE) {
        *error = "'" + parts[i] + "' is not a message, cannot set '" + parts[i + 1] + "' in it";
        return false;
      }
      text_open += parts[i] + " { ";
      text_close += " }";
      desc = f->message_type();
    } else {
      std::string v = value;
      const bool is_string = f->type() == FieldDescriptor::TYPE_STRING || f->type() == FieldDescriptor::TYPE_BYTES;
      if (f->cpp_type() == FieldDescriptor::CPPTYPE_MESSAGE) {
        text_open += parts[i] + " ";  // value is a text-format message body: field.path={a: 1}
      } else {
        if (is_string && !(v.size() >= 2 && v.front() == '"' && v.back() == '"')) v = Quote(v);
        text_open += parts[i] + ": ";
      }
      text_open += v;
    }
  }
  const std::string text = text_open + text_close;
  google::protobuf::TextFormat::Parser parser;
  FirstErrorCollector errors;
  parser.RecordErrorsTo(&errors);
  if (!parser.MergeFromString(text, config)) {
    *error = "bad value '" + value + "': " + errors.message;
    return false;
  }
  return true;
}

bool ConfigLoader::Load(const std::string& path, const std::vector<std::string>& overrides,
                        Message* config, ConfigError* error) {
  path_ = path;
  overridden_.clear();
  if (!path.empty()) {
    std::ifstream in(path);
    if (!in) {
      *error = ConfigError{path, 0, 0, "", "cannot open config file"};
      return false;
    }
    std::stringstream buf;
    buf << in.rdbuf();
    google::protobuf::TextFormat::Parser parser;
    FirstErrorCollector errors;
    parser.RecordErrorsTo(&errors);
    parser.WriteLocationsTo(&tree_);
    if (!parser.ParseFromString(buf.str(), config)) {
      *error = ConfigError{path, errors.line, errors.column, FieldFromMessage(errors.message), errors.message};
      return false;
    }
  }
  for (const auto& o : overrides) {
    std::string field, message;
    if (!ApplyOverride(o, config, &field, &message)) {
      *error = ConfigError{"--set", 0, 0, field, message};
      return false;
    }
    overridden_.push_back(field);
  }
  return true;
}

ConfigError ConfigLoader::ErrorAt(const Message& config, const std::string& field_path,
                                  const std::string& message) const {
  for (const auto& o : overridden_) {
    if (o == field_path) return ConfigError{"--set", 0, 0, field_path, message};
  }
  ConfigError err{path_, 0, 0, field_path, message};
  const Descriptor* desc = config.GetDescriptor();
  const google::protobuf::TextFormat::ParseInfoTree* tree = &tree_;
  const auto parts = Split(field_path, '.');
  for (size_t i = 0; i < parts.size() && tree && desc; ++i) {
    const FieldDescriptor* f = desc->FindFieldByName(parts[i]);
    if (!f) break;
    const int index = f->is_repeated() ? 0 : -1;
    if (i + 1 == parts.size()) {
      const auto loc = tree->GetLocation(f, index);
      if (loc.line >= 0) {
        err.line = loc.line + 1;
        err.column = loc.column + 1;
      }
    } else {
      tree = tree->GetTreeForNested(f, index);
      desc = f->message_type();
    }
  }
  return err;
}

}  // namespace mnemo
