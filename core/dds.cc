#include "core/dds.h"

#include <unistd.h>

#include <cstdlib>
#include <set>

#include <fastcdr/Cdr.h>
#include <fastcdr/FastBuffer.h>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <spdlog/spdlog.h>

#include "core/config.h"
#include "core/dds_discovery.h"
#include "core/dds_security.h"

namespace mtq::dds {
namespace {

std::mutex g_profiles_mu;
std::set<std::string> g_profiles_loaded;  // guarded by g_profiles_mu

void LoadProfilesOnce(const std::string& path) {
  std::lock_guard<std::mutex> lock(g_profiles_mu);
  if (g_profiles_loaded.count(path)) return;
  if (::access(path.c_str(), R_OK) != 0) throw DdsError("DDS profiles file not readable: " + path);
  if (fdds::DomainParticipantFactory::get_instance()->load_XML_profiles_file(path) !=
      ReturnCode_t::RETCODE_OK) {
    throw DdsError("cannot load DDS profiles from " + path);
  }
  g_profiles_loaded.insert(path);
}

std::string HostName() {
  char buf[256] = {0};
  ::gethostname(buf, sizeof(buf) - 1);
  return buf;
}

}  // namespace

uint64_t NowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

void FillHeader(const Identity& who, uint64_t seq, uint64_t policy_version, wire::MsgHeader* h) {
  h->run_id(who.run_id);
  h->role(who.role);
  h->sender_id(who.id);
  h->seq(seq);
  h->policy_version(policy_version);
  h->stamp_ns(NowNs());
}

namespace {

class RequesterFilter final : public fdds::IContentFilter {
 public:
  explicit RequesterFilter(RequesterAddress to) : to_(std::move(to)) {}
  bool evaluate(const SerializedPayload& payload, const FilterSampleInfo&,
                const GUID_t&) const override {
    return ReplyIsFor(payload, to_);
  }

 private:
  const RequesterAddress to_;
};

// Makes RequesterFilters from the parameters (requester_role, requester_id).
class RequesterFilterFactory : public fdds::IContentFilterFactory {
 public:
  ReturnCode_t create_content_filter(const char*, const char*, const fdds::TopicDataType*,
                                     const char*, const ParameterSeq& params,
                                     fdds::IContentFilter*& filter) override {
    if (params.length() != 2) return ReturnCode_t::RETCODE_BAD_PARAMETER;
    RequesterAddress to;
    to.role = params[0];
    char* end = nullptr;
    const unsigned long id = std::strtoul(params[1], &end, 10);
    if (end == params[1] || *end != '\0') return ReturnCode_t::RETCODE_BAD_PARAMETER;
    to.id = static_cast<uint32_t>(id);
    delete static_cast<RequesterFilter*>(filter);  // an update replaces the old one
    filter = new RequesterFilter(std::move(to));
    return ReturnCode_t::RETCODE_OK;
  }
  ReturnCode_t delete_content_filter(const char*, fdds::IContentFilter* filter) override {
    delete static_cast<RequesterFilter*>(filter);
    return ReturnCode_t::RETCODE_OK;
  }
};

RequesterFilterFactory g_requester_filters;  // stateless; shared by every participant

}  // namespace

bool ReplyIsFor(const eprosima::fastrtps::rtps::SerializedPayload_t& payload,
                const RequesterAddress& to) {
  try {
    eprosima::fastcdr::FastBuffer buffer(reinterpret_cast<char*>(payload.data), payload.length);
    eprosima::fastcdr::Cdr cdr(buffer, eprosima::fastcdr::Cdr::DEFAULT_ENDIAN,
                               eprosima::fastcdr::Cdr::DDS_CDR);
    cdr.read_encapsulation();
    wire::MsgHeader header;
    header.deserialize(cdr);  // SampleReply: header, requester_role, requester_id, ...
    std::string role;
    uint32_t id = 0;
    cdr >> role;
    cdr >> id;
    return role == to.role && id == to.id;
  } catch (const std::exception&) {
    return true;
  }
}

void ReaderRegistry::on_subscriber_discovery(fdds::DomainParticipant*,
                                             eprosima::fastrtps::rtps::ReaderDiscoveryInfo&& info) {
  using Status = eprosima::fastrtps::rtps::ReaderDiscoveryInfo::DISCOVERY_STATUS;
  std::lock_guard<std::mutex> lock(mu_);
  const auto& guid = info.info.guid();
  if (info.status == Status::REMOVED_READER) {
    reliable_.erase(guid);
  } else {
    reliable_[guid] = info.info.m_qos.m_reliability.kind == fdds::RELIABLE_RELIABILITY_QOS;
  }
}

bool ReaderRegistry::Reliable(const eprosima::fastrtps::rtps::GUID_t& reader) const {
  std::lock_guard<std::mutex> lock(mu_);
  const auto it = reliable_.find(reader);
  return it == reliable_.end() || it->second;
}

Participant::Participant(const config::DdsConfig& cfg) : identities_(cfg) {
  LoadProfilesOnce(ResolveRepoPath(cfg.profiles_file()));
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  // No status goes to the participant's listener (StatusMask::none()): it is
  // there for the discovery callbacks, which every mask gets.
  fdds::DomainParticipantQos qos;
  if (factory->get_participant_qos_from_profile(cfg.participant_profile(), qos) !=
      ReturnCode_t::RETCODE_OK) {
    throw DdsError("no DDS participant profile '" + cfg.participant_profile() + "' in " +
                   ResolveRepoPath(cfg.profiles_file()));
  }
  qos.wire_protocol().participant_id = cfg.participant_id();
  ApplyDiscovery(cfg.discovery(), &qos);
  if (cfg.security().enabled()) {
    const SecurityFiles files = SecurityFilesOf(cfg.security());
    CheckSecurityFiles(files);
    AddSecurityProperties(files, &qos);
  }
  if (cfg.statistics()) {
    // Read at creation: the participant then creates one statistics writer per topic named.
    qos.properties().properties().emplace_back("fastdds.statistics", kStatisticsTopics);
  }
  participant_ =
      factory->create_participant(cfg.domain_id(), qos, &readers_, fdds::StatusMask::none());
  if (participant_ == nullptr) {
    throw DdsError("cannot create DDS participant with profile '" + cfg.participant_profile() +
                   "' on domain " + std::to_string(cfg.domain_id()) + " (participant id " +
                   std::to_string(cfg.participant_id()) + ")" +
                   (cfg.security().enabled()
                        ? "; DDS security identity '" + cfg.security().identity() + "' in " +
                              ResolveRepoPath(cfg.security().dir()) +
                              ": Fast DDS's reason is in the lines above"
                        : std::string()));
  }
  // Writers filter for the readers that use the class only where it is registered.
  if (participant_->register_content_filter_factory(kRequesterFilterClass, &g_requester_filters) !=
      ReturnCode_t::RETCODE_OK) {
    throw DdsError("cannot register the content filter class " +
                   std::string(kRequesterFilterClass));
  }
  publisher_ = participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  subscriber_ = participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  if (publisher_ == nullptr || subscriber_ == nullptr) {
    throw DdsError("cannot create DDS publisher/subscriber");
  }
}

Participant::~Participant() {
  if (participant_ == nullptr) return;
  participant_->delete_contained_entities();
  fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
}

fdds::Topic* Participant::GetTopic(const std::string& name, fdds::TopicDataType* type) {
  fdds::TypeSupport support(type);  // takes ownership
  std::lock_guard<std::mutex> lock(mu_);
  auto it = topics_.find(name);
  if (it != topics_.end()) return it->second;
  support.register_type(participant_);
  fdds::Topic* topic =
      participant_->create_topic(name, support.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
  if (topic == nullptr) throw DdsError("cannot create topic " + name);
  topics_[name] = topic;
  return topic;
}

fdds::ContentFilteredTopic* Participant::FilteredForRequester(const std::string& name,
                                                              fdds::TopicDataType* type,
                                                              const RequesterAddress& to) {
  fdds::Topic* topic = GetTopic(name, type);
  std::string filtered;
  {
    std::lock_guard<std::mutex> lock(mu_);
    filtered = name + "/for/" + to.role + "/" + std::to_string(to.id) + "/" +
               std::to_string(filtered_topics_++);
  }
  fdds::ContentFilteredTopic* cft = participant_->create_contentfilteredtopic(
      filtered, topic, "requester_role = %0 AND requester_id = %1",
      {to.role, std::to_string(to.id)}, kRequesterFilterClass);
  if (cft == nullptr) throw DdsError("cannot create the filtered topic " + filtered);
  return cft;
}

void MatchCounter::Set(int n) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    count_.store(n);
  }
  cv_.notify_all();
}

bool MatchCounter::WaitFor(int n, std::chrono::milliseconds timeout) {
  std::unique_lock<std::mutex> lock(mu_);
  return cv_.wait_for(lock, timeout, [&] { return count_.load() >= n; });
}

StatusReporter::StatusReporter(Participant& p, Identity who, Counters counters,
                               std::chrono::milliseconds period)
    : writer_(p, kStatusTopic, "status_writer"),
      who_(std::move(who)),
      counters_(std::move(counters)),
      period_(period) {
  thread_ = std::thread([this] { Loop(); });
}

StatusReporter::~StatusReporter() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
  }
  cv_.notify_all();
  thread_.join();
}

void StatusReporter::SetState(const std::string& state) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    state_ = state;
  }
  PublishNow();
}

void StatusReporter::PublishNow() {
  wire::Status s;
  {
    std::lock_guard<std::mutex> lock(mu_);
    FillHeader(who_, ++seq_, 0, &s.header());
    s.state(state_);
  }
  s.host(HostName());
  s.pid(static_cast<int32_t>(::getpid()));
  s.counters_json(counters_ ? counters_() : "{}");
  writer_.Write(s);
}

void StatusReporter::Loop() {
  std::unique_lock<std::mutex> lock(mu_);
  while (!stop_) {
    lock.unlock();
    PublishNow();
    lock.lock();
    cv_.wait_for(lock, period_, [&] { return stop_; });
  }
}

}  // namespace mtq::dds
