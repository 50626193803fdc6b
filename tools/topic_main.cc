// mtq-topic: live view of the run's DDS topics, the ROS 2 verbs.
//   mtq-topic --config run.pbtxt list                 every endpoint in the domain
//   mtq-topic --config run.pbtxt echo mtq/metrics      print samples as one line each
//   mtq-topic --config run.pbtxt hz mtq/transitions    rate, min/max/std dev of the period
//   mtq-topic --config run.pbtxt bw mtq/policy         bytes per second
// --seconds N stops after N seconds (default: until Ctrl-C); --window N
// samples per hz/bw report.
#include <cmath>
#include <deque>
#include <iostream>
#include <map>
#include <mutex>
#include <set>

#include <fastdds/dds/domain/DomainParticipantListener.hpp>

#include "core/dds.h"
#include "core/json.h"
#include "core/process.h"

namespace {

using namespace mtq;
namespace fdds = eprosima::fastdds::dds;

// One line that summarises a sample (large payloads are summarised, not dumped).
std::string Summary(const wire::MsgHeader& h) {
  return mtq::JsonText(mtq::Json{{"run", h.run_id()},
                                 {"from", h.role() + ":" + std::to_string(h.sender_id())},
                                 {"seq", h.seq()},
                                 {"policy_version", h.policy_version()}});
}
std::string Describe(const wire::Status& s) {
  return Summary(s.header()) + " state=" + s.state() + " " + s.counters_json();
}
std::string Describe(const wire::TransitionBatch& s) {
  return Summary(s.header()) + " first_seq=" + std::to_string(s.first_transition_seq()) +
         " count=" + std::to_string(s.count());
}
std::string Describe(const wire::Weights& s) {
  return Summary(s.header()) + " kind=" + s.kind() + " version=" + std::to_string(s.version()) +
         " bytes=" + std::to_string(s.payload().size());
}
std::string Describe(const wire::SampleRequest& s) {
  return Summary(s.header()) + " request=" + std::to_string(s.request_id()) +
         " table=" + s.table() + " batch=" + std::to_string(s.batch_size());
}
std::string Describe(const wire::SampleReply& s) {
  return Summary(s.header()) + " to=" + s.requester_role() + ":" +
         std::to_string(s.requester_id()) + " request=" + std::to_string(s.request_id()) +
         " count=" + std::to_string(s.batch().count());
}
std::string Describe(const wire::Metric& s) {
  return Summary(s.header()) + " " + s.name() + " " + s.json();
}
std::string Describe(const wire::Control& s) {
  return Summary(s.header()) + " command=" + s.command() + " target=" + s.target() +
         " args=" + s.args();
}

struct Window {
  std::mutex mu;
  std::deque<std::pair<double, uint32_t>> samples;  // (arrival s, bytes), guarded by mu
};

double Now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

template <typename PubSubT>
int Watch(mtq::dds::Participant& p, const std::string& topic, const std::string& profile,
          const std::string& verb, int64_t seconds, int64_t window) {
  using T = typename PubSubT::type;
  Window w;
  PubSubT type;
  mtq::dds::Reader<PubSubT> reader(p, topic, profile, [&](T& s, const fdds::SampleInfo&) {
    if (verb == "echo") {
      std::cout << Describe(s) << std::endl;
      return;
    }
    const uint32_t bytes = type.getSerializedSizeProvider(&s)();
    std::lock_guard<std::mutex> lock(w.mu);
    w.samples.emplace_back(Now(), bytes);
    while (static_cast<int64_t>(w.samples.size()) > window) w.samples.pop_front();
  });
  const double t0 = Now();
  while (!SleepOrStop(1000)) {
    if (verb != "echo") {
      std::lock_guard<std::mutex> lock(w.mu);
      const size_t n = w.samples.size();
      if (n < 2) {
        std::cout << topic << ": no data yet (" << reader.matched() << " writers matched)"
                  << std::endl;
      } else {
        const double span = w.samples.back().first - w.samples.front().first;
        double mean = span / (n - 1), var = 0, lo = 1e9, hi = 0, bytes = 0;
        for (size_t i = 1; i < n; ++i) {
          const double d = w.samples[i].first - w.samples[i - 1].first;
          var += (d - mean) * (d - mean);
          lo = std::min(lo, d);
          hi = std::max(hi, d);
          bytes += w.samples[i].second;
        }
        char line[256];
        if (verb == "hz") {
          std::snprintf(line, sizeof(line),
                        "%s: rate %.2f Hz  min %.4f s  max %.4f s  std dev %.5f s  window %zu",
                        topic.c_str(), span > 0 ? (n - 1) / span : 0.0, lo, hi,
                        std::sqrt(var / (n - 1)), n);
        } else {
          std::snprintf(line, sizeof(line), "%s: %.1f KB/s  mean %.1f KB/sample  window %zu",
                        topic.c_str(), span > 0 ? bytes / span / 1024 : 0.0, bytes / (n - 1) / 1024,
                        n);
        }
        std::cout << line << std::endl;
      }
    }
    if (seconds > 0 && Now() - t0 >= seconds) break;
  }
  return 0;
}

class DiscoveryListener : public fdds::DomainParticipantListener {
 public:
  void on_publisher_discovery(fdds::DomainParticipant*,
                              eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) override {
    Add("writer", info.info.topicName().to_string(), info.info.typeName().to_string());
  }
  void on_subscriber_discovery(fdds::DomainParticipant*,
                               eprosima::fastrtps::rtps::ReaderDiscoveryInfo&& info) override {
    Add("reader", info.info.topicName().to_string(), info.info.typeName().to_string());
  }
  std::map<std::pair<std::string, std::string>, std::pair<int, int>> Snapshot() {
    std::lock_guard<std::mutex> lock(mu_);
    return topics_;
  }

 private:
  void Add(const std::string& kind, const std::string& topic, const std::string& type) {
    std::lock_guard<std::mutex> lock(mu_);
    auto& c = topics_[{topic, type}];
    (kind == "writer" ? c.first : c.second)++;
  }
  std::mutex mu_;
  std::map<std::pair<std::string, std::string>, std::pair<int, int>> topics_;  // guarded by mu_
};

}  // namespace

int main(int argc, char** argv) {
  int64_t seconds = 0, window = 100;
  return RunProcess(
      argc, argv, "topic", "Lists, echoes and measures the run's DDS topics.",
      [&](ProcessContext& ctx) {
        const std::vector<std::string>& pos = ctx.positional;  // the verb, then the topic
        if (pos.empty()) throw FlagError("usage: mtq-topic --config C list|echo|hz|bw [TOPIC]");
        const std::string verb = pos[0];
        mtq::dds::Participant participant(ctx.config().dds());
        if (verb == "list") {
          DiscoveryListener listener;
          participant.get()->set_listener(&listener);
          SleepOrStop(static_cast<int>(seconds > 0 ? seconds * 1000 : 2000));
          participant.get()->set_listener(nullptr);
          for (const auto& [key, counts] : listener.Snapshot()) {
            std::cout << key.first << "  [" << key.second << "]  writers " << counts.first
                      << "  readers " << counts.second << "\n";
          }
          return 0;
        }
        if (pos.size() < 2 || (verb != "echo" && verb != "hz" && verb != "bw")) {
          throw FlagError("usage: mtq-topic --config C list|echo|hz|bw TOPIC");
        }
        const std::string topic = pos[1];
        if (topic == mtq::dds::kStatusTopic)
          return Watch<wire::StatusPubSubType>(participant, topic, "status_reader", verb, seconds,
                                               window);
        if (topic == mtq::dds::kTransitionsTopic) {
          // A monitor must not take part in flow control: best effort, volatile.
          return Watch<wire::TransitionBatchPubSubType>(participant, topic, "monitor_reader", verb,
                                                        seconds, window);
        }
        if (topic == mtq::dds::kPolicyTopic || topic == mtq::dds::kDiscriminatorTopic) {
          return Watch<wire::WeightsPubSubType>(participant, topic, "policy_reader", verb, seconds,
                                                window);
        }
        if (topic == mtq::dds::kSampleRequestTopic)
          return Watch<wire::SampleRequestPubSubType>(participant, topic, "sample_request_reader",
                                                      verb, seconds, window);
        if (topic == mtq::dds::kSampleReplyTopic)
          return Watch<wire::SampleReplyPubSubType>(participant, topic, "sample_reply_reader", verb,
                                                    seconds, window);
        if (topic == mtq::dds::kMetricsTopic)
          return Watch<wire::MetricPubSubType>(participant, topic, "metrics_reader", verb, seconds,
                                               window);
        if (topic == mtq::dds::kControlTopic)
          return Watch<wire::ControlPubSubType>(participant, topic, "control_reader", verb, seconds,
                                                window);
        throw FlagError("unknown topic " + topic +
                        " (mtq/status, mtq/transitions, mtq/policy, mtq/discriminator, "
                        "mtq/sample_request, mtq/sample_reply, mtq/metrics, mtq/control)");
      },
      [&](FlagParser* flags) {
        flags->AddInt("seconds", &seconds, "stop after N seconds (0 = until Ctrl-C)");
        flags->AddInt("window", &window, "samples per hz/bw estimate");
      });
}
