#pragma once
// mnemo's own IDL (idl/mnemo/msg/*.idl), compiled into the binaries: the `mnemo/types` topic
// hands it to tools, recordings embed it as their schemas, and `mnemo echo` decodes with it.
#include <string>
#include <string_view>
#include <vector>

#include "idl/schema.h"

namespace mnemo::idl {

struct IdlFile {
  std::string_view name;  ///< "health.idl"
  std::string_view text;  ///< the file as it is in idl/mnemo/msg
};

/// Every file, dependencies first.
const std::vector<IdlFile>& BuiltinFiles();

/// The self-contained IDL for `type_name` ("mnemo::msg::Health"): its file and the files it
/// includes, dependencies first, with the `#` preprocessor lines removed. This is what an MCAP
/// `omgidl` schema holds (readers there do not follow #include). Empty when it is not a mnemo type.
std::string BuiltinSchemaText(std::string_view type_name);

/// All files parsed once (the build checks they parse: a test does).
const Schema& BuiltinSchema();

}  // namespace mnemo::idl
