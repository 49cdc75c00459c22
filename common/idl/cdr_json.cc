#include "idl/cdr_json.h"

#include <cstring>

namespace mnemo::idl {

std::string Base64(const uint8_t* data, size_t size) {
  static constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((size + 2) / 3 * 4);
  for (size_t i = 0; i < size; i += 3) {
    const uint32_t b0 = data[i];
    const uint32_t b1 = i + 1 < size ? data[i + 1] : 0;
    const uint32_t b2 = i + 2 < size ? data[i + 2] : 0;
    const uint32_t v = (b0 << 16) | (b1 << 8) | b2;
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += i + 1 < size ? kAlphabet[(v >> 6) & 63] : '=';
    out += i + 2 < size ? kAlphabet[v & 63] : '=';
  }
  return out;
}

namespace {

class Decoder {
 public:
  Decoder(const Schema& schema, const uint8_t* data, size_t size, bool little, const DecodeOptions& options)
      : schema_(schema), data_(data), size_(size), little_(little), options_(options) {}

  bool Struct(const StructDef& def, nlohmann::json* out) {
    *out = nlohmann::json::object();
    for (const auto& f : def.fields) {
      path_.push_back(f.name);
      nlohmann::json v;
      if (!Value(f.type, &v)) return false;
      (*out)[f.name] = std::move(v);
      path_.pop_back();
    }
    return true;
  }

  bool Done() {
    if (pos_ == size_) return true;
    // Fast CDR pads a payload to a multiple of 4; anything beyond is not ours.
    if (size_ - pos_ < 4) {
      for (size_t i = pos_; i < size_; ++i) {
        if (data_[i] != 0) return Fail("non-zero padding after the sample");
      }
      return true;
    }
    return Fail(std::to_string(size_ - pos_) + " bytes left after the sample");
  }

  const std::string& error() const { return error_; }

 private:
  bool Fail(const std::string& what) {
    std::string where;
    for (const auto& p : path_) where += (where.empty() || p[0] == '[' ? "" : ".") + p;
    error_ = "offset " + std::to_string(pos_ + 4) + (where.empty() ? "" : " (" + where + ")") + ": " + what;
    return false;
  }

  // Alignment is relative to the first byte after the encapsulation header.
  bool Align(size_t n) {
    const size_t aligned = (pos_ + n - 1) / n * n;
    if (aligned > size_) return Fail("payload ends inside padding");
    pos_ = aligned;
    return true;
  }

  bool Raw(size_t n, uint64_t* v) {
    if (!Align(n)) return false;
    if (size_ - pos_ < n) return Fail("payload ends inside a " + std::to_string(n) + "-byte value");
    uint64_t r = 0;
    for (size_t i = 0; i < n; ++i) {
      const uint64_t b = data_[pos_ + (little_ ? i : n - 1 - i)];
      r |= b << (8 * i);
    }
    pos_ += n;
    *v = r;
    return true;
  }

  bool Count(uint32_t bound, size_t min_element_size, uint32_t* count) {
    uint64_t v = 0;
    if (!Raw(4, &v)) return false;
    if (bound != 0 && v > bound) return Fail("length " + std::to_string(v) + " over the bound " + std::to_string(bound));
    // A count beyond what the rest of the payload can hold is refused before anything is allocated.
    if (min_element_size > 0 && v > (size_ - pos_) / min_element_size) {
      return Fail("length " + std::to_string(v) + " is more than the payload holds");
    }
    *count = static_cast<uint32_t>(v);
    return true;
  }

  // nlohmann throws when dumping invalid UTF-8: such a string (its bytes at `raw`) becomes a marker.
  static nlohmann::json JsonString(std::string s, const char* raw) {
    try {
      (void)nlohmann::json(s).dump();
      return s;
    } catch (const nlohmann::json::exception&) {
      return nlohmann::json{{"invalid_utf8_base64", Base64(reinterpret_cast<const uint8_t*>(raw), s.size())}};
    }
  }

  static size_t MinSize(const TypeRef& t) {
    if (t.kind == Kind::kString || t.kind == Kind::kSequence) return 4;
    if (t.kind == Kind::kStruct) return 1;  // every struct has a field; each takes a byte at least
    if (t.kind == Kind::kArray) return t.bound * MinSize(*t.element);
    return PrimitiveSize(t.kind);
  }

  // An integer of T's size, little-endian, as T (its sign from the two's complement bits).
  template <class T>
  bool Integer(nlohmann::json* out) {
    uint64_t v = 0;
    if (!Raw(sizeof(T), &v)) return false;
    *out = static_cast<T>(v);
    return true;
  }

  bool Value(const TypeRef& t, nlohmann::json* out) {
    uint64_t v = 0;
    switch (t.kind) {
      case Kind::kBool:
        if (!Raw(1, &v)) return false;
        if (v > 1) return Fail("boolean " + std::to_string(v));
        *out = v == 1;
        return true;
      case Kind::kOctet: case Kind::kUInt8: case Kind::kChar: return Integer<uint8_t>(out);
      case Kind::kInt8: return Integer<int8_t>(out);
      case Kind::kInt16: return Integer<int16_t>(out);
      case Kind::kUInt16: return Integer<uint16_t>(out);
      case Kind::kInt32: return Integer<int32_t>(out);
      case Kind::kUInt32: return Integer<uint32_t>(out);
      case Kind::kInt64: return Integer<int64_t>(out);
      case Kind::kUInt64: return Integer<uint64_t>(out);
      case Kind::kFloat32: {
        if (!Raw(4, &v)) return false;
        const uint32_t bits = static_cast<uint32_t>(v);
        float f;
        std::memcpy(&f, &bits, 4);
        *out = f;
        return true;
      }
      case Kind::kFloat64: {
        if (!Raw(8, &v)) return false;
        double d;
        std::memcpy(&d, &v, 8);
        *out = d;
        return true;
      }
      case Kind::kEnum: {
        if (!Raw(4, &v)) return false;
        const EnumDef* e = schema_.FindEnum(t.name);
        if (e == nullptr) return Fail("enum " + t.name + " is not in the schema");
        if (v >= e->enumerators.size()) return Fail("value " + std::to_string(v) + " is not an enumerator of " + t.name);
        if (options_.enum_names) {
          *out = e->enumerators[v];
        } else {
          *out = v;
        }
        return true;
      }
      case Kind::kString: {
        uint32_t n = 0;
        if (!Count(0, 1, &n)) return false;
        if (n == 0) {  // some writers send 0 for an empty string; Fast CDR sends 1 and a NUL
          *out = "";
          return true;
        }
        if (t.bound != 0 && n - 1 > t.bound) return Fail("string of " + std::to_string(n - 1) + " over the bound " + std::to_string(t.bound));
        if (data_[pos_ + n - 1] != 0) return Fail("string without its terminating NUL");
        std::string s(reinterpret_cast<const char*>(data_ + pos_), n - 1);
        *out = JsonString(std::move(s), reinterpret_cast<const char*>(data_ + pos_));
        pos_ += n;
        return true;
      }
      case Kind::kSequence: {
        const TypeRef& e = *t.element;
        uint32_t n = 0;
        if (!Count(t.bound, MinSize(e), &n)) return false;
        if (e.kind == Kind::kOctet || e.kind == Kind::kUInt8) {
          if (n > options_.max_inline_bytes) {
            *out = nlohmann::json{{"size", n}};
          } else {
            *out = Base64(data_ + pos_, n);
          }
          pos_ += n;
          return true;
        }
        *out = nlohmann::json::array();
        for (uint32_t i = 0; i < n; ++i) {
          path_.push_back("[" + std::to_string(i) + "]");
          nlohmann::json item;
          if (!Value(e, &item)) return false;
          out->push_back(std::move(item));
          path_.pop_back();
        }
        return true;
      }
      case Kind::kArray: {
        const TypeRef& e = *t.element;
        if (t.bound * MinSize(e) > size_ - pos_) return Fail("array of " + std::to_string(t.bound) + " runs past the payload");
        if (e.kind == Kind::kOctet || e.kind == Kind::kUInt8) {
          *out = t.bound > options_.max_inline_bytes ? nlohmann::json{{"size", t.bound}} : nlohmann::json(Base64(data_ + pos_, t.bound));
          pos_ += t.bound;
          return true;
        }
        if (e.kind == Kind::kChar) {
          // A fixed char array holds a NUL-terminated string (PlainFrame's ids): the text up to
          // the first NUL, or all of it when it fills the array.
          const auto* c = reinterpret_cast<const char*>(data_ + pos_);
          std::string text(c, strnlen(c, t.bound));
          pos_ += t.bound;
          *out = JsonString(std::move(text), c);
          return true;
        }
        *out = nlohmann::json::array();
        for (uint32_t i = 0; i < t.bound; ++i) {
          path_.push_back("[" + std::to_string(i) + "]");
          nlohmann::json item;
          if (!Value(e, &item)) return false;
          out->push_back(std::move(item));
          path_.pop_back();
        }
        return true;
      }
      case Kind::kStruct: {
        const StructDef* s = schema_.FindStruct(t.name);
        if (s == nullptr) return Fail("struct " + t.name + " is not in the schema");
        return Struct(*s, out);
      }
    }
    return Fail("unsupported type");
  }

  const Schema& schema_;
  const uint8_t* data_;
  size_t size_;
  bool little_;
  const DecodeOptions& options_;
  size_t pos_ = 0;
  std::vector<std::string> path_;
  std::string error_;
};

}  // namespace

bool DecodeCdr(const Schema& schema, std::string_view type_name, const uint8_t* data, size_t size,
               const DecodeOptions& options, nlohmann::json* out, std::string* error) {
  const StructDef* def = schema.FindStruct(type_name);
  if (def == nullptr) {
    *error = "type '" + std::string(type_name) + "' is not in the schema";
    return false;
  }
  if (size < 4) {
    *error = "payload of " + std::to_string(size) + " bytes has no encapsulation header";
    return false;
  }
  // Encapsulation ids: 0x0000 CDR_BE, 0x0001 CDR_LE (XCDR1 plain). Parameter lists (mutable
  // types) and XCDR2 are not what mnemo's final types are sent as.
  if (data[0] != 0 || data[1] > 1) {
    *error = "encapsulation " + std::to_string(data[0] * 256 + data[1]) + " is not plain CDR (0 or 1)";
    return false;
  }
  Decoder d(schema, data + 4, size - 4, data[1] == 1, options);
  if (!d.Struct(*def, out) || !d.Done()) {
    *error = d.error();
    return false;
  }
  return true;
}

}  // namespace mnemo::idl
