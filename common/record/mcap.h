#pragma once
// MCAP recordings (https://mcap.dev/spec, version 0), written from the specification: no Debian
// package provides an MCAP library for C++. `mnemo record` writes them, `mnemo play` and `mnemo
// eval` read them; Foxglove and the MCAP reference readers open them too (the suite checks
// that with @mcap/core).
//
// What is written: header; schemas and channels in the data section as they appear; messages in
// uncompressed chunks with their message indexes; data end with the data-section CRC; a summary
// (schemas, channels, statistics, chunk indexes) with its offsets and CRC; footer. A recording
// cut short by a crash still reads up to its last complete chunk (streaming readers).
// Plain C++, no DDS. Times are nanoseconds since the Unix epoch.
#include <cstdint>
#include <cstdio>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace mnemo::mcap {

struct Schema {
  uint16_t id = 0;
  std::string name;      ///< "mnemo::msg::Health"
  std::string encoding;  ///< "omgidl"
  std::string data;      ///< the IDL text
};

struct Channel {
  uint16_t id = 0;
  uint16_t schema_id = 0;
  std::string topic;
  std::string message_encoding;  ///< "cdr"
  std::map<std::string, std::string> metadata;
};

struct Message {
  uint16_t channel_id = 0;
  uint32_t sequence = 0;
  uint64_t log_time = 0;      ///< when the recorder received it
  uint64_t publish_time = 0;  ///< when its writer wrote it (the DDS source timestamp)
  const uint8_t* data = nullptr;  ///< valid only during the callback
  size_t size = 0;
};

struct WriterOptions {
  std::string profile;          ///< MCAP profile field; "" (no ROS profile)
  std::string library = "mnemo";
  /// A chunk is written once its messages reach this many bytes (and at Close).
  size_t chunk_size = 4u << 20;
};

class Writer {
 public:
  /// nullptr and `error` set when the file cannot be created.
  static std::unique_ptr<Writer> Create(const std::string& path, const WriterOptions& options, std::string* error);
  /// Closes the file if Close() was not called (errors are then only logged to stderr).
  ~Writer();
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  /// Ids start at 1 (0 means "no schema" in MCAP).
  uint16_t AddSchema(const std::string& name, const std::string& encoding, const std::string& data);
  uint16_t AddChannel(uint16_t schema_id, const std::string& topic, const std::string& message_encoding,
                      const std::map<std::string, std::string>& metadata);
  /// False and `error` on a write failure or an unknown channel.
  bool Write(uint16_t channel_id, uint32_t sequence, uint64_t log_time, uint64_t publish_time, const uint8_t* data,
             size_t size, std::string* error);
  /// Writes the last chunk, the summary and the footer. False and `error` when the disk refused.
  bool Close(std::string* error);

  uint64_t message_count() const { return message_count_; }
  uint64_t bytes_written() const { return offset_; }

 private:
  struct ChunkIndex;
  Writer() = default;
  void Put(const std::string& bytes);
  bool FlushChunk(std::string* error);

  std::FILE* file_ = nullptr;
  std::string path_;
  WriterOptions options_;
  uint64_t offset_ = 0;
  uint32_t data_crc_ = 0;
  bool failed_ = false;
  bool closed_ = false;
  std::vector<Schema> schemas_;
  std::vector<Channel> channels_;
  std::string chunk_;  // records of the open chunk
  uint64_t chunk_start_ = 0, chunk_end_ = 0;
  std::map<uint16_t, std::vector<std::pair<uint64_t, uint64_t>>> chunk_index_;  // channel -> (log_time, offset)
  std::vector<std::unique_ptr<ChunkIndex>> chunk_indexes_;
  uint64_t message_count_ = 0, start_time_ = UINT64_MAX, end_time_ = 0;
  std::map<uint16_t, uint64_t> channel_counts_;
};

struct ReadSummary {
  std::string profile, library;
  uint64_t messages = 0;
  uint64_t chunks = 0;
  bool complete = false;  ///< data end, summary and footer present and their CRCs right
};

struct ReadCallbacks {
  std::function<void(const Schema&)> on_schema;
  std::function<void(const Channel&)> on_channel;
  /// Return false to stop reading (not an error).
  std::function<bool(const Message&)> on_message;
};

/// Reads a recording in file order, checking every length against the file, every CRC that is
/// not zero, and that each message's channel and each channel's schema came before it.
/// Compressed chunks are refused with their compression named (mnemo writes none).
/// `allow_truncated`: a file that ends before its data end (a recorder killed mid-write)
/// yields what it holds, and summary->complete is false; otherwise that is an error.
bool ReadFile(const std::string& path, const ReadCallbacks& callbacks, bool allow_truncated, ReadSummary* summary,
              std::string* error);
/// As ReadFile, on bytes in memory.
bool ReadBytes(const std::string& bytes, const ReadCallbacks& callbacks, bool allow_truncated, ReadSummary* summary,
               std::string* error);

}  // namespace mnemo::mcap
