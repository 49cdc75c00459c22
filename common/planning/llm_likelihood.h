#pragma once
// LLM-LSP's likelihoods: a language model is asked how likely a receptacle of a type, in a room
// of a type, holds an object of a type, with the paper's prompt (setting and role, an example,
// the query), answered as a percentage; or, where the server returns log-probabilities, the
// yes/no form: P = p(Yes) / (p(Yes) + p(No)) of the first answer token. Answers are kept per
// (object type, receptacle type, room type) for the provider's life (and across runs in the
// client's response cache). When the endpoint fails or answers something that is no
// probability, the fallback provider (the learned model) answers, and for `cooldown_s` after a
// failed call every unanswered query goes straight to the fallback: a down server costs one
// timeout, not one per receptacle.
#include <atomic>
#include <map>
#include <memory>
#include <mutex>
#include <tuple>

#include "llm/chat_client.h"
#include "planning/likelihood.h"

namespace mnemo::planning {

class LlmLikelihood : public LikelihoodProvider {
 public:
  struct Options {
    bool logprobs = false;  ///< the yes/no log-probability form instead of a stated percentage
    double cooldown_s = 30;
  };
  /// The answers and counts, shared by the providers of successive policies (a new learned
  /// fallback each policy update, the same model answers).
  struct Shared {
    std::shared_ptr<llm::ChatClient> client;
    Options options;
    std::mutex mutex;
    std::map<std::tuple<std::string, std::string, std::string>, double> answers;  // (room, receptacle, object)
    std::chrono::steady_clock::time_point down_until{};
    std::atomic<int64_t> asked{0}, fallbacks{0}, unparsable{0};
  };
  static std::shared_ptr<Shared> MakeShared(std::shared_ptr<llm::ChatClient> client, const Options& options);

  LlmLikelihood(std::shared_ptr<Shared> shared, std::shared_ptr<const LikelihoodProvider> fallback)
      : shared_(std::move(shared)), fallback_(std::move(fallback)) {}
  double P(const std::string& room_type, const std::string& receptacle_type, const std::string& object_type) const override;
  std::string name() const override { return "llm"; }
  /// The language model is asked for P only; the stopping model is the fallback's.
  std::optional<double> ExpectedInstances(const std::string& object_type) const override {
    return fallback_->ExpectedInstances(object_type);
  }
  std::optional<double> MissRate(const std::string& receptacle_type) const override {
    return fallback_->MissRate(receptacle_type);
  }
  const LikelihoodProvider& fallback() const { return *fallback_; }

  /// The prompts, public for the benchmark and tests.
  static llm::Request ProbabilityRequest(const std::string& room_type, const std::string& receptacle_type, const std::string& object_type);
  static llm::Request YesNoRequest(const std::string& room_type, const std::string& receptacle_type, const std::string& object_type);
  /// The answer of a reply to either request; nullopt when it holds none.
  static std::optional<double> Answer(const llm::Reply& reply, bool logprobs);

 private:
  std::shared_ptr<Shared> shared_;
  std::shared_ptr<const LikelihoodProvider> fallback_;
};

}  // namespace mnemo::planning
