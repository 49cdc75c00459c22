#include "feedback_config.h"

namespace mnemo::feedback {

bool ValidateConfig(const config::FeedbackConfig& c, const ConfigLoader& loader, ConfigError* error) {
  auto fail = [&](const std::string& field, const std::string& why) {
    *error = loader.ErrorAt(c, field, why);
    return false;
  };
  if (c.database().empty()) return fail("database", "is required (a path to the SQLite file)");
  if (!(c.completion_grace_s() >= 0 && c.completion_grace_s() <= 3600)) return fail("completion_grace_s", "must be in [0, 3600]");
  if (!(c.stale_after_s() > 0 && c.stale_after_s() <= 7 * 86400)) return fail("stale_after_s", "must be in (0, 604800]");
  if (c.max_in_flight() < 1 || c.max_in_flight() > 100000) return fail("max_in_flight", "must be in [1, 100000]");
  if (c.max_steps() < 1 || c.max_steps() > 100000) return fail("max_steps", "must be in [1, 100000]");
  if (!(c.max_database_mib() >= 0 && c.max_database_mib() <= 1e7)) return fail("max_database_mib", "must be in [0, 1e7] (0: no limit)");
  return true;
}

CollectorOptions CollectorOptionsFrom(const config::FeedbackConfig& c) {
  CollectorOptions o;
  o.completion_grace_s = c.completion_grace_s();
  o.stale_after_s = c.stale_after_s();
  o.max_in_flight = static_cast<size_t>(c.max_in_flight());
  o.max_steps = static_cast<size_t>(c.max_steps());
  return o;
}

}  // namespace mnemo::feedback
