#pragma once
// Who writes and reads each topic. Every process declares its endpoints once
// (services/<s>/<s>_topics.h, tools/mnemo/cli_topics.h); a service's participant refuses to make
// an endpoint its declaration lacks, so the declarations cannot fall behind the code; and
// `mnemo topics --contract` prints the docs' topic table from them (docs/architecture.md, which a
// test compares with it).
#include <string>
#include <string_view>
#include <vector>

#include "dds/topics.h"

namespace mnemo::dds {

struct TopicUse {
  const TopicSpec* topic = nullptr;
  /// Empty: the endpoint always exists; else when it does ("publish_compressed", "demonstrator").
  std::string_view when;
};

struct Endpoints {
  std::string_view process;      ///< "memory"; the CLI's roles are named by their verbs
  std::vector<TopicUse> writes;  ///< mnemo/health and mnemo/types are every service's: not listed
  std::vector<TopicUse> reads;

  bool Writes(std::string_view topic) const;
  bool Reads(std::string_view topic) const;
};

/// Every service writes its health (in ROS 2 mode also on /diagnostics) and announces the types it
/// writes; no declaration lists them.
bool EveryServiceWrites(std::string_view topic);

/// Whether `declared` lets its process make a writer (`write`) or reader on `topic`; false with
/// `error` naming the process, the topic and where to declare it.
bool MayUse(const Endpoints& declared, const TopicSpec& topic, bool write, std::string* error);

/// The "published by" / "read by" cell of `topic` over `processes`: each process that writes
/// (reads) it, with its condition in parentheses, joined by ", "; "every service" for health and
/// types.
std::string WritersOf(const TopicSpec& topic, const std::vector<const Endpoints*>& processes);
std::string ReadersOf(const TopicSpec& topic, const std::vector<const Endpoints*>& processes);

}  // namespace mnemo::dds
