#include "record/mcap.h"

#include <cstring>
#include <fstream>
#include <iterator>
#include <set>

#include <zlib.h>

namespace mnemo::mcap {
namespace {

constexpr char kMagic[] = "\x89MCAP0\r\n";
constexpr size_t kMagicSize = 8;

enum Op : uint8_t {
  kHeader = 0x01, kFooter = 0x02, kSchema = 0x03, kChannel = 0x04, kMessage = 0x05, kChunk = 0x06,
  kMessageIndex = 0x07, kChunkIndex = 0x08, kStatistics = 0x0B, kSummaryOffset = 0x0E, kDataEnd = 0x0F,
};

uint32_t Crc(uint32_t crc, const void* data, size_t size) {
  return static_cast<uint32_t>(crc32(crc, static_cast<const Bytef*>(data), static_cast<uInt>(size)));
}

// Little-endian encoders for record fields.
void U8(std::string* s, uint8_t v) { s->push_back(static_cast<char>(v)); }
void U16(std::string* s, uint16_t v) { for (int i = 0; i < 2; ++i) s->push_back(static_cast<char>(v >> (8 * i))); }
void U32(std::string* s, uint32_t v) { for (int i = 0; i < 4; ++i) s->push_back(static_cast<char>(v >> (8 * i))); }
void U64(std::string* s, uint64_t v) { for (int i = 0; i < 8; ++i) s->push_back(static_cast<char>(v >> (8 * i))); }
void Str(std::string* s, const std::string& v) { U32(s, static_cast<uint32_t>(v.size())); s->append(v); }

std::string Record(uint8_t op, const std::string& body) {
  std::string r;
  U8(&r, op);
  U64(&r, body.size());
  r += body;
  return r;
}

std::string SchemaBody(const Schema& s) {
  std::string b;
  U16(&b, s.id);
  Str(&b, s.name);
  Str(&b, s.encoding);
  Str(&b, s.data);
  return b;
}

std::string ChannelBody(const Channel& c) {
  std::string b;
  U16(&b, c.id);
  U16(&b, c.schema_id);
  Str(&b, c.topic);
  Str(&b, c.message_encoding);
  std::string map;
  for (const auto& [k, v] : c.metadata) {
    Str(&map, k);
    Str(&map, v);
  }
  Str(&b, map);
  return b;
}

}  // namespace

struct Writer::ChunkIndex {
  uint64_t start = 0, end = 0, chunk_offset = 0, chunk_length = 0, index_length = 0, size = 0;
  std::map<uint16_t, uint64_t> index_offsets;
};

std::unique_ptr<Writer> Writer::Create(const std::string& path, const WriterOptions& options, std::string* error) {
  std::unique_ptr<Writer> w(new Writer());
  w->file_ = std::fopen(path.c_str(), "wb");
  if (w->file_ == nullptr) {
    *error = "cannot create " + path + ": " + std::strerror(errno);
    return nullptr;
  }
  w->path_ = path;
  w->options_ = options;
  w->Put(std::string(kMagic, kMagicSize));
  std::string header;
  Str(&header, options.profile);
  Str(&header, options.library);
  w->Put(Record(kHeader, header));
  if (w->failed_) {
    *error = "cannot write " + path + ": " + std::strerror(errno);
    return nullptr;
  }
  return w;
}

Writer::~Writer() {
  if (!closed_) {
    std::string error;
    if (!Close(&error)) std::fprintf(stderr, "mcap: %s\n", error.c_str());
  }
}

void Writer::Put(const std::string& bytes) {
  if (failed_) return;
  if (std::fwrite(bytes.data(), 1, bytes.size(), file_) != bytes.size()) failed_ = true;
  data_crc_ = Crc(data_crc_, bytes.data(), bytes.size());
  offset_ += bytes.size();
}

uint16_t Writer::AddSchema(const std::string& name, const std::string& encoding, const std::string& data) {
  Schema s{static_cast<uint16_t>(schemas_.size() + 1), name, encoding, data};
  Put(Record(kSchema, SchemaBody(s)));
  schemas_.push_back(std::move(s));
  return schemas_.back().id;
}

uint16_t Writer::AddChannel(uint16_t schema_id, const std::string& topic, const std::string& message_encoding,
                            const std::map<std::string, std::string>& metadata) {
  Channel c{static_cast<uint16_t>(channels_.size() + 1), schema_id, topic, message_encoding, metadata};
  Put(Record(kChannel, ChannelBody(c)));
  channels_.push_back(std::move(c));
  return channels_.back().id;
}

bool Writer::Write(uint16_t channel_id, uint32_t sequence, uint64_t log_time, uint64_t publish_time,
                   const uint8_t* data, size_t size, std::string* error) {
  if (closed_) {
    *error = path_ + " is closed";
    return false;
  }
  if (channel_id == 0 || channel_id > channels_.size()) {
    *error = "unknown channel " + std::to_string(channel_id);
    return false;
  }
  std::string body;
  U16(&body, channel_id);
  U32(&body, sequence);
  U64(&body, log_time);
  U64(&body, publish_time);
  body.append(reinterpret_cast<const char*>(data), size);
  if (chunk_.empty()) {
    chunk_start_ = log_time;
    chunk_end_ = log_time;
  }
  chunk_start_ = std::min(chunk_start_, log_time);
  chunk_end_ = std::max(chunk_end_, log_time);
  chunk_index_[channel_id].emplace_back(log_time, chunk_.size());
  chunk_ += Record(kMessage, body);
  ++message_count_;
  ++channel_counts_[channel_id];
  start_time_ = std::min(start_time_, log_time);
  end_time_ = std::max(end_time_, log_time);
  if (chunk_.size() >= options_.chunk_size && !FlushChunk(error)) return false;
  if (failed_) {
    *error = "cannot write " + path_ + ": " + std::strerror(errno);
    return false;
  }
  return true;
}

bool Writer::FlushChunk(std::string* error) {
  if (chunk_.empty()) return true;
  auto index = std::make_unique<ChunkIndex>();
  index->start = chunk_start_;
  index->end = chunk_end_;
  index->chunk_offset = offset_;
  index->size = chunk_.size();
  std::string body;
  U64(&body, chunk_start_);
  U64(&body, chunk_end_);
  U64(&body, chunk_.size());
  U32(&body, Crc(0, chunk_.data(), chunk_.size()));
  Str(&body, "");  // no compression: Debian's zstd/lz4 would do, but frames are JPEG/PNG already
  U64(&body, chunk_.size());
  body += chunk_;
  const std::string record = Record(kChunk, body);
  Put(record);
  index->chunk_length = record.size();
  const uint64_t index_start = offset_;
  for (const auto& [channel, entries] : chunk_index_) {
    std::string b;
    U16(&b, channel);
    std::string array;
    for (const auto& [t, off] : entries) {
      U64(&array, t);
      U64(&array, off);
    }
    Str(&b, array);
    index->index_offsets[channel] = offset_;
    Put(Record(kMessageIndex, b));
  }
  index->index_length = offset_ - index_start;
  chunk_indexes_.push_back(std::move(index));
  chunk_.clear();
  chunk_index_.clear();
  std::fflush(file_);
  if (failed_) {
    *error = "cannot write " + path_ + ": " + std::strerror(errno);
    return false;
  }
  return true;
}

bool Writer::Close(std::string* error) {
  if (closed_) return true;
  closed_ = true;
  if (!FlushChunk(error)) {
    std::fclose(file_);
    return false;
  }
  std::string data_end;
  U32(&data_end, data_crc_);
  Put(Record(kDataEnd, data_end));

  // Summary: each group's records, then where each group is.
  const uint64_t summary_start = offset_;
  uint32_t summary_crc = 0;
  auto put_summary = [&](const std::string& bytes) {
    summary_crc = Crc(summary_crc, bytes.data(), bytes.size());
    Put(bytes);
  };
  struct Group { uint8_t op; uint64_t start, length; };
  std::vector<Group> groups;
  auto group = [&](uint8_t op, const std::vector<std::string>& records) {
    if (records.empty()) return;
    const uint64_t start = offset_;
    for (const auto& r : records) put_summary(r);
    groups.push_back({op, start, offset_ - start});
  };
  std::vector<std::string> records;
  for (const auto& s : schemas_) records.push_back(Record(kSchema, SchemaBody(s)));
  group(kSchema, records);
  records.clear();
  for (const auto& c : channels_) records.push_back(Record(kChannel, ChannelBody(c)));
  group(kChannel, records);
  std::string stats;
  U64(&stats, message_count_);
  U16(&stats, static_cast<uint16_t>(schemas_.size()));
  U32(&stats, static_cast<uint32_t>(channels_.size()));
  U32(&stats, 0);  // attachments
  U32(&stats, 0);  // metadata
  U32(&stats, static_cast<uint32_t>(chunk_indexes_.size()));
  U64(&stats, message_count_ ? start_time_ : 0);
  U64(&stats, message_count_ ? end_time_ : 0);
  std::string counts;
  for (const auto& [ch, n] : channel_counts_) {
    U16(&counts, ch);
    U64(&counts, n);
  }
  Str(&stats, counts);
  group(kStatistics, {Record(kStatistics, stats)});
  records.clear();
  for (const auto& ci : chunk_indexes_) {
    std::string b;
    U64(&b, ci->start);
    U64(&b, ci->end);
    U64(&b, ci->chunk_offset);
    U64(&b, ci->chunk_length);
    std::string offsets;
    for (const auto& [ch, off] : ci->index_offsets) {
      U16(&offsets, ch);
      U64(&offsets, off);
    }
    Str(&b, offsets);
    U64(&b, ci->index_length);
    Str(&b, "");
    U64(&b, ci->size);
    U64(&b, ci->size);
    records.push_back(Record(kChunkIndex, b));
  }
  group(kChunkIndex, records);
  const uint64_t offsets_start = offset_;
  for (const auto& g : groups) {
    std::string b;
    U8(&b, g.op);
    U64(&b, g.start);
    U64(&b, g.length);
    put_summary(Record(kSummaryOffset, b));
  }
  // Footer: its CRC covers the summary and the footer's fields before it.
  std::string footer;
  U8(&footer, kFooter);
  U64(&footer, 8 + 8 + 4);
  U64(&footer, summary_start);
  U64(&footer, offsets_start);
  summary_crc = Crc(summary_crc, footer.data(), footer.size());
  U32(&footer, summary_crc);
  Put(footer);
  Put(std::string(kMagic, kMagicSize));
  const bool write_ok = !failed_;
  const bool close_ok = std::fclose(file_) == 0;
  if (!write_ok || !close_ok) {
    *error = "cannot write " + path_ + ": " + std::strerror(errno);
    return false;
  }
  return true;
}

// ---------------------------------------------------------------------------------------------
// Reading.

namespace {

// A bounds-checked cursor over one record's body.
class Cursor {
 public:
  Cursor(const uint8_t* p, size_t n) : p_(p), n_(n) {}
  bool U8(uint8_t* v) { return Take(1, v); }
  bool U16(uint16_t* v) { return Take(2, v); }
  bool U32(uint32_t* v) { return Take(4, v); }
  bool U64(uint64_t* v) { return Take(8, v); }
  bool Str(std::string* s) {
    uint32_t n = 0;
    if (!U32(&n) || n > n_ - pos_) return false;
    s->assign(reinterpret_cast<const char*>(p_ + pos_), n);
    pos_ += n;
    return true;
  }
  bool Map(std::map<std::string, std::string>* m) {
    uint32_t n = 0;
    if (!U32(&n) || n > n_ - pos_) return false;
    Cursor inner(p_ + pos_, n);
    pos_ += n;
    while (inner.left() > 0) {
      std::string k, v;
      if (!inner.Str(&k) || !inner.Str(&v)) return false;
      (*m)[k] = v;
    }
    return true;
  }
  size_t left() const { return n_ - pos_; }
  const uint8_t* here() const { return p_ + pos_; }
  void Skip(size_t n) { pos_ += std::min(n, left()); }

 private:
  template <class T>
  bool Take(size_t n, T* v) {
    if (left() < n) return false;
    uint64_t r = 0;
    for (size_t i = 0; i < n; ++i) r |= static_cast<uint64_t>(p_[pos_ + i]) << (8 * i);
    *v = static_cast<T>(r);
    pos_ += n;
    return true;
  }
  const uint8_t* p_;
  size_t n_;
  size_t pos_ = 0;
};

class Parser {
 public:
  Parser(const ReadCallbacks& cb, ReadSummary* summary) : cb_(cb), summary_(summary) {}

  // One record of the data section (top level or inside a chunk). `stop` set when the caller
  // asked to stop.
  bool Record(uint8_t op, const uint8_t* body, size_t size, bool in_chunk, bool* stop, std::string* error) {
    Cursor c(body, size);
    switch (op) {
      case kHeader:
        if (in_chunk || !c.Str(&summary_->profile) || !c.Str(&summary_->library)) return Bad("header", error);
        return true;
      case kSchema: {
        Schema s;
        if (!c.U16(&s.id) || !c.Str(&s.name) || !c.Str(&s.encoding)) return Bad("schema", error);
        uint32_t n = 0;
        if (!c.U32(&n) || n > c.left()) return Bad("schema", error);
        s.data.assign(reinterpret_cast<const char*>(c.here()), n);
        if (s.id == 0) return Bad("schema (id 0)", error);
        if (schemas_.insert(s.id).second && cb_.on_schema) cb_.on_schema(s);
        return true;
      }
      case kChannel: {
        Channel ch;
        if (!c.U16(&ch.id) || !c.U16(&ch.schema_id) || !c.Str(&ch.topic) || !c.Str(&ch.message_encoding) ||
            !c.Map(&ch.metadata)) {
          return Bad("channel", error);
        }
        if (ch.schema_id != 0 && !schemas_.count(ch.schema_id)) {
          *error = "channel " + std::to_string(ch.id) + " (" + ch.topic + ") names schema " +
                   std::to_string(ch.schema_id) + " before it was defined";
          return false;
        }
        if (channels_.insert(ch.id).second && cb_.on_channel) cb_.on_channel(ch);
        return true;
      }
      case kMessage: {
        Message m;
        if (!c.U16(&m.channel_id) || !c.U32(&m.sequence) || !c.U64(&m.log_time) || !c.U64(&m.publish_time)) {
          return Bad("message", error);
        }
        if (!channels_.count(m.channel_id)) {
          *error = "message on channel " + std::to_string(m.channel_id) + " before that channel was defined";
          return false;
        }
        m.data = c.here();
        m.size = c.left();
        ++summary_->messages;
        if (cb_.on_message && !cb_.on_message(m)) *stop = true;
        return true;
      }
      case kChunk: {
        if (in_chunk) return Bad("chunk inside a chunk", error);
        uint64_t start = 0, end = 0, usize = 0, rsize = 0;
        uint32_t crc = 0;
        std::string compression;
        if (!c.U64(&start) || !c.U64(&end) || !c.U64(&usize) || !c.U32(&crc) || !c.Str(&compression) ||
            !c.U64(&rsize) || rsize > c.left()) {
          return Bad("chunk", error);
        }
        if (!compression.empty()) {
          *error = "chunk compressed with '" + compression + "': only uncompressed chunks are read";
          return false;
        }
        if (usize != rsize) return Bad("chunk (sizes disagree)", error);
        const uint8_t* records = c.here();
        if (crc != 0 && Crc(0, records, rsize) != crc) {
          *error = "chunk " + std::to_string(summary_->chunks) + ": CRC mismatch";
          return false;
        }
        ++summary_->chunks;
        return Records(records, rsize, true, stop, error);
      }
      default:
        return true;  // message indexes and records this reader does not need: skipped, as the spec says
    }
  }

  bool Records(const uint8_t* p, size_t n, bool in_chunk, bool* stop, std::string* error) {
    size_t pos = 0;
    while (pos < n && !*stop) {
      if (n - pos < 9) return Bad("record header", error);
      const uint8_t op = p[pos];
      uint64_t len = 0;
      for (int i = 0; i < 8; ++i) len |= static_cast<uint64_t>(p[pos + 1 + i]) << (8 * i);
      if (len > n - pos - 9) {
        *error = "record at " + std::to_string(pos) + (in_chunk ? " of a chunk" : "") + " runs past its end";
        return false;
      }
      if (!Record(op, p + pos + 9, len, in_chunk, stop, error)) return false;
      pos += 9 + len;
    }
    return true;
  }

 private:
  static bool Bad(const std::string& what, std::string* error) {
    *error = "malformed " + what + " record";
    return false;
  }
  const ReadCallbacks& cb_;
  ReadSummary* summary_;
  std::set<uint16_t> schemas_, channels_;
};

}  // namespace

bool ReadBytes(const std::string& bytes, const ReadCallbacks& callbacks, bool allow_truncated, ReadSummary* summary,
               std::string* error) {
  *summary = ReadSummary();
  const auto* p = reinterpret_cast<const uint8_t*>(bytes.data());
  const size_t n = bytes.size();
  if (n < kMagicSize || std::memcmp(p, kMagic, kMagicSize) != 0) {
    *error = "not an MCAP file (no magic)";
    return false;
  }
  Parser parser(callbacks, summary);
  size_t pos = kMagicSize;
  bool stop = false;
  bool first = true;
  while (!stop) {
    if (n - pos < 9) {
      if (allow_truncated) return true;
      *error = "file ends at byte " + std::to_string(n) + " before its data end record (truncated?)";
      return false;
    }
    const uint8_t op = p[pos];
    uint64_t len = 0;
    for (int i = 0; i < 8; ++i) len |= static_cast<uint64_t>(p[pos + 1 + i]) << (8 * i);
    if (first && op != kHeader) {
      *error = "the first record is not a header";
      return false;
    }
    first = false;
    if (len > n - pos - 9) {
      if (allow_truncated) return true;
      *error = "record at byte " + std::to_string(pos) + " runs past the end of the file (truncated?)";
      return false;
    }
    if (op == kDataEnd) {
      Cursor c(p + pos + 9, len);
      uint32_t crc = 0;
      if (!c.U32(&crc)) {
        *error = "malformed data end record";
        return false;
      }
      if (crc != 0 && Crc(0, p, pos) != crc) {
        *error = "data section CRC mismatch";
        return false;
      }
      pos += 9 + len;
      break;
    }
    if (op == kFooter) {
      *error = "footer before the data end record";
      return false;
    }
    if (!parser.Record(op, p + pos + 9, len, false, &stop, error)) return false;
    pos += 9 + len;
  }
  if (stop) return true;
  // Summary and footer: the footer's CRC covers the summary and the footer up to the CRC.
  if (n - pos < kMagicSize + 29 || std::memcmp(p + n - kMagicSize, kMagic, kMagicSize) != 0) {
    if (allow_truncated) return true;  // every message was read; only the summary is missing
    *error = "no footer and closing magic after the data end";
    return false;
  }
  const size_t footer = n - kMagicSize - 29;
  Cursor f(p + footer, 29);
  uint8_t op = 0;
  uint64_t len = 0, summary_start = 0, offsets_start = 0;
  uint32_t crc = 0;
  f.U8(&op);
  f.U64(&len);
  f.U64(&summary_start);
  f.U64(&offsets_start);
  f.U32(&crc);
  if (op != kFooter || len != 20) {
    *error = "malformed footer";
    return false;
  }
  if (summary_start != 0) {
    if (summary_start < pos || summary_start > footer) {
      *error = "footer's summary start " + std::to_string(summary_start) + " is outside the summary";
      return false;
    }
    if (crc != 0 && Crc(0, p + summary_start, footer + 25 - summary_start) != crc) {
      *error = "summary CRC mismatch";
      return false;
    }
  }
  summary->complete = true;
  return true;
}

bool ReadFile(const std::string& path, const ReadCallbacks& callbacks, bool allow_truncated, ReadSummary* summary,
              std::string* error) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    *error = "cannot open " + path;
    return false;
  }
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (!ReadBytes(bytes, callbacks, allow_truncated, summary, error)) {
    *error = path + ": " + *error;
    return false;
  }
  return true;
}

}  // namespace mnemo::mcap
