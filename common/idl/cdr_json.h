#pragma once
// CDR (XCDR version 1, plain, either byte order) to JSON by a parsed IDL schema: `mnemo echo`
// prints every topic with it, `mnemo hz` reads stamps with it. Input is a serialized payload as
// it travels on the wire: a 4-byte encapsulation header, then the data, aligned relative to the
// end of that header. Hostile input is refused with the offset and field, never read past.
#include <cstdint>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "idl/schema.h"

namespace mnemo::idl {

struct DecodeOptions {
  /// Sequences of octets (images, blobs) longer than this become {"size": N} instead of a
  /// base64 string: a frame's 900 kB of pixels is not something to print.
  size_t max_inline_bytes = 64;
  /// Enums as their enumerator's name ("TASK_RUNNING"); false: as numbers (what omgidl
  /// deserializers give).
  bool enum_names = true;
};

/// Decodes one sample of struct `type_name`. False, with where and why in `error`, when the
/// payload does not hold such a sample (short, bad header, counts beyond the payload or bound,
/// enumerator out of range, bytes left over).
bool DecodeCdr(const Schema& schema, std::string_view type_name, const uint8_t* data, size_t size,
               const DecodeOptions& options, nlohmann::json* out, std::string* error);

std::string Base64(const uint8_t* data, size_t size);

}  // namespace mnemo::idl
