#include "trainer_config.h"

namespace mnemo::trainer {

bool ValidateConfig(const config::TrainerConfig& c, const ConfigLoader& loader, ConfigError* error) {
  if (c.round_episodes() < 1 || c.round_episodes() > 100000) {
    *error = loader.ErrorAt(c, "round_episodes", "must be in [1, 100000]");
    return false;
  }
  if (!(c.backoff_strength() > 0 && c.backoff_strength() <= 1000)) {
    *error = loader.ErrorAt(c, "backoff_strength", "must be in (0, 1000]");
    return false;
  }
  if (!c.has_episodes()) return true;
  const auto& e = c.episodes();
  // Named from the config's root, so the loader finds the line (or the --set) that set it.
  auto fail = [&](const char* field, const std::string& why) {
    *error = loader.ErrorAt(c, std::string("episodes.") + field, why);
    return false;
  };
  if (!e.has_first_seed() || !e.has_last_seed()) return fail(e.has_first_seed() ? "last_seed" : "first_seed", "must be set");
  if (e.last_seed() < e.first_seed()) return fail("last_seed", "must be >= first_seed");
  if (e.last_seed() - e.first_seed() >= 100000) return fail("last_seed", "at most 100000 homes in the pool");
  if (e.sampling() != "ddaft" && e.sampling() != "uniform" && e.sampling() != "sequential") {
    return fail("sampling", "must be \"ddaft\", \"uniform\" or \"sequential\", not \"" + e.sampling() + "\"");
  }
  if (!(e.temperature() > 0 && e.temperature() <= 1000)) return fail("temperature", "must be in (0, 1000]");
  if (!(e.worker_lost_s() > 0 && e.worker_lost_s() <= 3600)) return fail("worker_lost_s", "must be in (0, 3600]");
  if (!(e.start_timeout_s() > 0 && e.start_timeout_s() <= 3600)) return fail("start_timeout_s", "must be in (0, 3600]");
  if (!(e.episode_timeout_s() > 0 && e.episode_timeout_s() <= 86400)) return fail("episode_timeout_s", "must be in (0, 86400]");
  if (e.max_retries() > 100) return fail("max_retries", "must be at most 100");
  if (e.run_id().size() > 64 || e.run_id().find('/') != std::string::npos) {
    return fail("run_id", "must be at most 64 characters, without '/'");
  }
  return true;
}

planning::LearnedLikelihood::Options LikelihoodOptionsFrom(const config::TrainerConfig& c) {
  return planning::LearnedLikelihood::Options{c.backoff_strength()};
}

SamplerOptions SamplerOptionsFrom(const config::EpisodeSource& e) {
  SamplerOptions so;
  so.sampling = e.sampling() == "uniform" ? Sampling::kUniform : Sampling::kDdaft;  // sequential: the assigner's order
  so.temperature = e.temperature();
  return so;
}

AssignerOptions AssignerOptionsFrom(const config::EpisodeSource& e, const std::string& run_id) {
  AssignerOptions ao;
  ao.run_id = run_id;
  ao.sequential = e.sampling() == "sequential";
  ao.max_rollouts = e.max_rollouts();
  ao.worker_lost_s = e.worker_lost_s();
  ao.start_timeout_s = e.start_timeout_s();
  ao.episode_timeout_s = e.episode_timeout_s();
  ao.max_retries = e.max_retries();
  ao.stall_s = 2;  // the node's run loop polls five times a second
  return ao;
}

}  // namespace mnemo::trainer
