#pragma once
// A parsed OMG IDL schema, for tools that handle mnemo samples without compiled types: `mnemo
// echo` decodes CDR to JSON with it, and recordings carry the same IDL text (MCAP `omgidl`
// schemas) so other tools decode them too.
//
// The subset is the one mnemo's idl/ uses: modules, structs, enums, constants, `@key`, the
// primitive types, bounded and unbounded strings and sequences, and fixed-size arrays with
// literal sizes (PlainFrame's pixels). Anything else (unions, typedefs, inheritance) is refused
// with the line it is on, never guessed at. Plain C++, no DDS.
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace mnemo::idl {

enum class Kind {
  kBool, kOctet, kChar, kInt8, kUInt8, kInt16, kUInt16, kInt32, kUInt32, kInt64, kUInt64,
  kFloat32, kFloat64, kString, kSequence, kStruct, kEnum,
  kArray,  ///< T[N]: N elements, no count on the wire
};

struct TypeRef {
  Kind kind = Kind::kInt32;
  uint32_t bound = 0;                    ///< strings and sequences: 0 unbounded; arrays: the size
  std::string name;                      ///< structs and enums: the scoped name, "mnemo::msg::Pose"
  std::shared_ptr<const TypeRef> element;  ///< sequences and arrays: the element type
};

struct Field {
  std::string name;
  TypeRef type;
  bool key = false;
};

struct StructDef {
  std::string name;  ///< scoped
  std::vector<Field> fields;
};

struct EnumDef {
  std::string name;  ///< scoped
  std::vector<std::string> enumerators;  ///< in value order, from 0
};

class Schema {
 public:
  /// Parses `text` (several files may be concatenated; `#` preprocessor lines are skipped, so
  /// `#include`d files must be part of `text`, before their users). False, with the line and
  /// what was wrong in `error`, when the text is not in the subset above.
  static bool Parse(std::string_view text, Schema* out, std::string* error);

  /// A struct by scoped name ("mnemo::msg::Health"; a leading "::" is allowed); nullptr if none.
  const StructDef* FindStruct(std::string_view name) const;
  const EnumDef* FindEnum(std::string_view name) const;
  const std::map<std::string, StructDef, std::less<>>& structs() const { return structs_; }
  /// Adds (or replaces) a struct built in code; its nested structs must be added too.
  void AddStruct(StructDef def) { structs_[def.name] = std::move(def); }

 private:
  friend class Parser;
  std::map<std::string, StructDef, std::less<>> structs_;
  std::map<std::string, EnumDef, std::less<>> enums_;
};

/// Size and alignment in CDR of a primitive kind (enums: 4); 0 for strings, sequences, structs.
size_t PrimitiveSize(Kind kind);

}  // namespace mnemo::idl
