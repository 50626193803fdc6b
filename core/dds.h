// Fast DDS helpers: a participant created from the repository's XML profiles,
// typed writers and readers with named QoS profiles, and message headers.
//
// QoS lives in deploy/dds_profiles.xml, one data_writer/data_reader profile
// per topic (see deploy/README.md for why each topic has the QoS it has).
#ifndef MTQ_CORE_DDS_H_
#define MTQ_CORE_DDS_H_

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <stdexcept>
#include <string>
#include <thread>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/ContentFilteredTopic.hpp>
#include <fastdds/dds/topic/IContentFilterFactory.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include "core/dds_identity.h"
#include "idl/config.pb.h"
#include "idl/mtq_wire.h"
#include "idl/mtq_wirePubSubTypes.h"

namespace mtq::dds {

namespace fdds = eprosima::fastdds::dds;

// Topic names, one place.
inline constexpr const char* kStatusTopic = "mtq/status";
inline constexpr const char* kTransitionsTopic = "mtq/transitions";
// The single-life actor's transitions again, for the discriminator (its
// baseline and online count): a second topic, so that only replay servers
// count as readers of mtq/transitions (the actor's flow control and resends).
inline constexpr const char* kLifeTransitionsTopic = "mtq/life_transitions";
inline constexpr const char* kPolicyTopic = "mtq/policy";
inline constexpr const char* kDiscriminatorTopic = "mtq/discriminator";
inline constexpr const char* kSampleRequestTopic = "mtq/sample_request";
inline constexpr const char* kSampleReplyTopic = "mtq/sample_reply";
inline constexpr const char* kMetricsTopic = "mtq/metrics";
inline constexpr const char* kControlTopic = "mtq/control";
// The Fast DDS statistics a participant publishes with dds.statistics (the
// value of its "fastdds.statistics" property; topic names in
// fastdds/statistics/topic_names.hpp).
inline constexpr const char* kStatisticsTopics =
    "PUBLICATION_THROUGHPUT_TOPIC;SUBSCRIPTION_THROUGHPUT_TOPIC;HISTORY_LATENCY_TOPIC;"
    "RESENT_DATAS_TOPIC;RTPS_LOST_TOPIC;DATA_COUNT_TOPIC";

class DdsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Who is sending: stamped into every Header.
struct Identity {
  std::string run_id;
  std::string role;
  uint32_t id = 0;
};

// Reply topics carry every requester's answers. A reader that passes its
// address reads through a ContentFilteredTopic of this filter class, which
// keeps the samples whose (requester_role, requester_id) match, so the
// others never fill its history or cost it a deserialisation. Every
// participant registers the class, so Fast DDS can also filter at the writer
// where its writer-side conditions hold (then the sample is not sent at all).
// Fast DDS's SQL filter would need TypeObject code (fastddsgen -typeobject);
// this one reads the two fields from the CDR.
inline constexpr const char* kRequesterFilterClass = "MTQ_REQUESTER";
struct RequesterAddress {
  std::string role;
  uint32_t id = 0;
};
// True if the serialized SampleReply is addressed to `to` (also true when the
// payload does not decode: the reader's type support then rejects it).
bool ReplyIsFor(const eprosima::fastrtps::rtps::SerializedPayload_t& payload,
                const RequesterAddress& to);

uint64_t NowNs();
void FillHeader(const Identity& who, uint64_t seq, uint64_t policy_version, wire::MsgHeader* h);

// The QoS reliability of every reader discovered in the domain, by GUID:
// what a writer needs to tell a reliable reader (a replay server) from a
// best-effort one (mtq-topic's monitor), since Fast DDS 2.9 does not report
// a matched reader's QoS (get_matched_subscription_data is unsupported).
class ReaderRegistry : public fdds::DomainParticipantListener {
 public:
  void on_subscriber_discovery(fdds::DomainParticipant*,
                               eprosima::fastrtps::rtps::ReaderDiscoveryInfo&& info) override;
  // True if reliable, false if best effort; unknown (not discovered yet):
  // true, so that a race with discovery errs the way the actors did before.
  bool Reliable(const eprosima::fastrtps::rtps::GUID_t& reader) const;

 private:
  mutable std::mutex mu_;
  std::map<eprosima::fastrtps::rtps::GUID_t, bool> reliable_;  // guarded by mu_
};

// The security identity of the tools that only watch: may read every topic
// and publish none (launch/mtqlib/security.py).
inline constexpr const char* kMonitorIdentity = "monitor";
// The identity of the operator's commands (mtq-control): publishes mtq/control.
inline constexpr const char* kOperatorIdentity = "operator";
// The identity of a pod's probes (mtq-status --identity probe): reads
// mtq/status only, so that no pod holds the monitor's key, which reads the
// weights and the transitions too.
inline constexpr const char* kProbeIdentity = "probe";

// A tool's DDS settings: it only watches, so it publishes no statistics of
// its own (dds.statistics is for the run's processes), and it uses the
// monitor's identity when security is on, and with a discovery server it
// is a super client (it learns every endpoint, not only those it matches).
inline config::DdsConfig WatcherDds(config::DdsConfig dds) {
  dds.set_statistics(false);
  dds.mutable_security()->set_identity(kMonitorIdentity);
  dds.mutable_discovery()->set_watcher(true);
  return dds;
}

// One DomainParticipant per process, from the profiles file and the domain id
// of the config. Owns the publisher, subscriber and topics.
class Participant {
 public:
  explicit Participant(const config::DdsConfig& cfg);
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  fdds::DomainParticipant* get() const { return participant_; }
  const ReaderRegistry& readers() const { return readers_; }
  // Which certificate wrote a sample (dds_identity.h); passes all without security.
  const WriterIdentity& identities() const { return identities_; }
  fdds::Publisher* publisher() const { return publisher_; }
  fdds::Subscriber* subscriber() const { return subscriber_; }
  // Registers the type on first use and returns the one Topic of that name.
  fdds::Topic* GetTopic(const std::string& name, fdds::TopicDataType* type);
  // A new ContentFilteredTopic of `name` that passes the samples addressed to
  // `to` (kRequesterFilterClass).
  fdds::ContentFilteredTopic* FilteredForRequester(const std::string& name,
                                                   fdds::TopicDataType* type,
                                                   const RequesterAddress& to);

 private:
  ReaderRegistry readers_;  // the participant's listener: outlives it
  WriterIdentity identities_;
  fdds::DomainParticipant* participant_ = nullptr;
  fdds::Publisher* publisher_ = nullptr;
  fdds::Subscriber* subscriber_ = nullptr;
  std::mutex mu_;
  std::map<std::string, fdds::Topic*> topics_;  // guarded by mu_
  int filtered_topics_ = 0;                     // guarded by mu_: unique names
};

// Counts matched endpoints and lets callers wait for discovery (never a fixed sleep).
class MatchCounter {
 public:
  void Set(int n);
  int count() const { return count_.load(); }
  bool WaitFor(int n, std::chrono::milliseconds timeout);

 private:
  std::atomic<int> count_{0};
  std::mutex mu_;
  std::condition_variable cv_;
};

template <typename PubSubT>
class Writer : public fdds::DataWriterListener {
 public:
  using T = typename PubSubT::type;
  Writer(Participant& p, const std::string& topic, const std::string& profile) : p_(p) {
    fdds::Topic* t = p.GetTopic(topic, new PubSubT());
    writer_ = p.publisher()->create_datawriter_with_profile(t, profile, this);
    if (writer_ == nullptr) {
      throw DdsError("cannot create writer on " + topic + " with profile '" + profile + "'");
    }
  }
  ~Writer() override { p_.publisher()->delete_datawriter(writer_); }
  bool Write(T& sample) { return writer_->write(&sample); }
  int matched() const { return matched_.count(); }
  // The matched readers that are reliable: on mtq/transitions, the replay
  // servers, without the best-effort monitors that never take part in flow
  // control or store anything.
  int reliable_matched() const {
    std::lock_guard<std::mutex> lock(readers_mu_);
    int n = 0;
    for (const auto& g : matched_readers_) n += p_.readers().Reliable(g) ? 1 : 0;
    return n;
  }
  bool WaitForMatch(int n, std::chrono::milliseconds timeout) {
    return matched_.WaitFor(n, timeout);
  }
  fdds::DataWriter* get() const { return writer_; }
  // Readers matched since creation; grows when a reader (re)joins.
  int total_matches() const { return total_matches_.load(); }
  void on_publication_matched(fdds::DataWriter*,
                              const fdds::PublicationMatchedStatus& info) override {
    {
      std::lock_guard<std::mutex> lock(readers_mu_);
      const auto guid = eprosima::fastrtps::rtps::iHandle2GUID(info.last_subscription_handle);
      if (info.current_count_change > 0) matched_readers_.insert(guid);
      if (info.current_count_change < 0) matched_readers_.erase(guid);
    }
    total_matches_.store(info.total_count);
    matched_.Set(info.current_count);
  }

 private:
  Participant& p_;
  fdds::DataWriter* writer_ = nullptr;
  MatchCounter matched_;
  std::atomic<int> total_matches_{0};
  mutable std::mutex readers_mu_;
  std::set<eprosima::fastrtps::rtps::GUID_t> matched_readers_;  // guarded by readers_mu_
};

// Calls `on_sample` from the DDS listener thread for every valid sample.
// The callback must not throw for bad content: validate, count and drop.
// Without a callback the reader is polled with Take(): samples then wait in
// the reader's history, which (with KEEP_ALL) is how a slow consumer pushes
// back on its writers instead of dropping data.
template <typename PubSubT>
class Reader : public fdds::DataReaderListener {
 public:
  using T = typename PubSubT::type;
  using Callback = std::function<void(T&, const fdds::SampleInfo&)>;
  // With `only_for`, only samples addressed to it arrive (reply topics).
  Reader(Participant& p, const std::string& topic, const std::string& profile, Callback cb,
         const RequesterAddress* only_for = nullptr)
      : p_(p), cb_(std::move(cb)) {
    fdds::TopicDescription* t = nullptr;
    if (only_for != nullptr) {
      t = filtered_ = p.FilteredForRequester(topic, new PubSubT(), *only_for);
    } else {
      t = p.GetTopic(topic, new PubSubT());
    }
    reader_ = p.subscriber()->create_datareader_with_profile(t, profile, this);
    if (reader_ == nullptr) {
      if (filtered_ != nullptr) p.get()->delete_contentfilteredtopic(filtered_);
      throw DdsError("cannot create reader on " + topic + " with profile '" + profile + "'");
    }
  }
  ~Reader() override {
    reader_->set_listener(nullptr);
    p_.subscriber()->delete_datareader(reader_);
    if (filtered_ != nullptr) p_.get()->delete_contentfilteredtopic(filtered_);
  }
  int matched() const { return matched_.count(); }
  bool WaitForMatch(int n, std::chrono::milliseconds timeout) {
    return matched_.WaitFor(n, timeout);
  }
  void on_subscription_matched(fdds::DataReader*,
                               const fdds::SubscriptionMatchedStatus& info) override {
    matched_.Set(info.current_count);
  }
  // Polling mode: the next valid sample, if any (and its info: who wrote it).
  bool Take(T* out, fdds::SampleInfo* info) {
    while (reader_->take_next_sample(out, info) == ReturnCode_t::RETCODE_OK) {
      if (info->valid_data) return true;
    }
    return false;
  }
  bool Take(T* out) {
    fdds::SampleInfo info;
    return Take(out, &info);
  }
  // Polling mode: waits up to `timeout` for data to arrive.
  bool WaitForData(std::chrono::milliseconds timeout) {
    return reader_->wait_for_unread_message(
        eprosima::fastrtps::Duration_t(0, static_cast<uint32_t>(timeout.count() * 1000000)));
  }
  void on_data_available(fdds::DataReader* reader) override {
    if (!cb_) return;  // polled with Take()
    fdds::SampleInfo info;
    while (reader->take_next_sample(&sample_, &info) == ReturnCode_t::RETCODE_OK) {
      if (info.valid_data) cb_(sample_, info);
    }
  }

 private:
  Participant& p_;
  Callback cb_;
  fdds::DataReader* reader_ = nullptr;
  fdds::ContentFilteredTopic* filtered_ = nullptr;  // ours, when only_for was given
  MatchCounter matched_;
  T sample_;  // reused: only the listener thread touches it
};

// Publishes this process's Status every period with counters from a callback.
class StatusReporter {
 public:
  using Counters = std::function<std::string()>;  // returns a flat JSON object
  StatusReporter(Participant& p, Identity who, Counters counters,
                 std::chrono::milliseconds period = std::chrono::milliseconds(500));
  ~StatusReporter();
  void SetState(const std::string& state);
  void PublishNow();

 private:
  void Loop();
  Writer<wire::StatusPubSubType> writer_;
  Identity who_;
  Counters counters_;
  std::chrono::milliseconds period_;
  std::mutex mu_;
  std::condition_variable cv_;
  std::string state_ = "starting";  // guarded by mu_
  bool stop_ = false;               // guarded by mu_
  uint64_t seq_ = 0;                // guarded by mu_
  std::thread thread_;
};

}  // namespace mtq::dds

#endif  // MTQ_CORE_DDS_H_
