#include "llm_likelihood.h"

#include <algorithm>
#include <cctype>
#include <cmath>

namespace mnemo::planning {
namespace {

/// ProcTHOR type names as words: "CounterTop" -> "countertop", "living_room" -> "living room"
/// (the paper's prompt writes "tabletopdecor", "bedroom").
std::string Words(const std::string& type) {
  std::string out;
  for (char c : type) out += c == '_' ? ' ' : static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

constexpr const char* kSetting =
    "You are serving as part of a system in which a robot needs to find objects located around a household. "
    "You will be asked to estimate the probability (a value between 0% and 100%) of where objects are located in "
    "that house, leveraging your considerable experience in how human occupied spaces are located. You must "
    "produce a numerical value and nothing else, as it is important to the overall functioning of the system. "
    "Here is an example exchange for an arbitrary house:\n"
    "User: \"What is the likelihood that I find eggs in the refrigerator in the kitchen.\" You: \"90%\"\n"
    "The logic here is that there is a high likelihood that a typical refrigerator in the kitchen contains eggs, "
    "but it is not guaranteed as not all refrigerators have eggs.";

}  // namespace

std::shared_ptr<LlmLikelihood::Shared> LlmLikelihood::MakeShared(std::shared_ptr<llm::ChatClient> client, const Options& options) {
  auto s = std::make_shared<Shared>();
  s->client = std::move(client);
  s->options = options;
  return s;
}

llm::Request LlmLikelihood::ProbabilityRequest(const std::string& room, const std::string& receptacle, const std::string& object) {
  llm::Request r;
  r.messages.push_back(llm::Message::Text("system", kSetting));
  r.messages.push_back(llm::Message::Text("user", "Here is your prompt for today: \"What is the likelihood that the " +
                                                      Words(receptacle) + " in the " + Words(room) + " contains a " +
                                                      Words(object) + "?\""));
  r.max_tokens = 8;
  return r;
}

llm::Request LlmLikelihood::YesNoRequest(const std::string& room, const std::string& receptacle, const std::string& object) {
  llm::Request r;
  r.messages.push_back(llm::Message::Text(
      "system", "You are serving as part of a system in which a robot needs to find objects located around a household. "
                "Answer Yes or No and nothing else."));
  r.messages.push_back(llm::Message::Text("user", "Is it likely that the " + Words(receptacle) + " in the " + Words(room) +
                                                      " contains a " + Words(object) + "?"));
  r.max_tokens = 1;
  r.top_logprobs = 10;
  return r;
}

std::optional<double> LlmLikelihood::Answer(const llm::Reply& reply, bool logprobs) {
  if (!reply.ok) return std::nullopt;
  if (!logprobs) return llm::ParseProbability(reply.content);
  double yes = 0, no = 0;
  for (const auto& t : reply.first_token_logprobs) {
    std::string w;
    for (char c : t.token) {
      if (std::isalpha(static_cast<unsigned char>(c))) w += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    }
    if (w == "yes") yes += std::exp(t.logprob);
    if (w == "no") no += std::exp(t.logprob);
  }
  if (!(yes + no > 0)) return std::nullopt;
  return yes / (yes + no);
}

double LlmLikelihood::P(const std::string& room, const std::string& receptacle, const std::string& object) const {
  Shared& s = *shared_;
  const auto key = std::make_tuple(room, receptacle, object);
  {
    std::lock_guard<std::mutex> lock(s.mutex);
    auto it = s.answers.find(key);
    if (it != s.answers.end()) return it->second;
    if (std::chrono::steady_clock::now() < s.down_until) {
      ++s.fallbacks;
      return fallback_->P(room, receptacle, object);
    }
  }
  ++s.asked;
  const bool lp = s.options.logprobs;
  const llm::Reply reply = s.client->Complete(lp ? YesNoRequest(room, receptacle, object) : ProbabilityRequest(room, receptacle, object));
  const auto p = Answer(reply, lp);
  std::lock_guard<std::mutex> lock(s.mutex);
  if (!p) {
    if (reply.ok) ++s.unparsable;  // answered, but no probability in it: asking again would not help
    else s.down_until = std::chrono::steady_clock::now() + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                                              std::chrono::duration<double>(s.options.cooldown_s));
    ++s.fallbacks;
    const double f = fallback_->P(room, receptacle, object);
    if (reply.ok) s.answers[key] = f;
    return f;
  }
  // Never exactly 0 or 1: the search model multiplies by (1 - p) and a receptacle "certainly
  // empty" would never be searched however much else fails.
  const double clamped = std::clamp(*p, 0.001, 0.999);
  s.answers[key] = clamped;
  return clamped;
}

}  // namespace mnemo::planning
