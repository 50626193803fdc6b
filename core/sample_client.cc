#include "core/sample_client.h"

#include <algorithm>

namespace mtq::dds {
namespace {

// Clients made in this process so far: client i owns the request ids whose top
// byte is i.
std::atomic<uint32_t> g_clients{0};

}  // namespace

SampleClient::SampleClient(Participant& p, Identity who, std::string table, uint32_t batch_size,
                           int depth, std::chrono::milliseconds resend_after)
    : who_(std::move(who)),
      identities_(p.identities()),
      table_(std::move(table)),
      batch_size_(batch_size),
      depth_(depth),
      resend_after_(resend_after),
      requests_(p, kSampleRequestTopic, "sample_request_writer") {
  seq_ = RestartSafeSeqBase();
  // Clients of one process share (role, id), so the replies of one reach all:
  // each owns the request ids whose top byte is its index in the process.
  client_ = g_clients.fetch_add(1) & 0xff;
  next_request_ = (static_cast<uint64_t>(client_) << 56) | 1;
  // Only this process's replies reach the reader (the topic's filter).
  const RequesterAddress me{who_.role, who_.id};
  replies_ = std::make_unique<Reader<wire::SampleReplyPubSubType>>(
      p, kSampleReplyTopic, "sample_reply_reader",
      [this](wire::SampleReply& r, const fdds::SampleInfo& info) { OnReply(r, info); }, &me);
}

bool ReplyToBatch(const wire::SampleReply& r, int num_tasks, Batch* b, std::string* kind,
                  std::string* detail) {
  if (!BatchFromWire(r.batch(), b, kind, detail)) return false;
  if (!r.prior_q().empty()) {
    if (r.prior_q().size() != static_cast<size_t>(b->size)) {
      *kind = "wrong_dims";
      *detail = "prior_q size " + std::to_string(r.prior_q().size());
      return false;
    }
    b->prior_q.assign(r.prior_q().begin(), r.prior_q().end());
  }
  if (r.demo_count() > static_cast<uint32_t>(b->size)) {
    *kind = "wrong_dims";
    *detail = "demo_count " + std::to_string(r.demo_count()) + " > size " + std::to_string(b->size);
    return false;
  }
  b->demo_count = static_cast<int>(r.demo_count());
  // Values too: a reply is trusted no more than any other sample.
  return BatchValuesValid(*b, num_tasks, kind, detail);
}

void SampleClient::OnReply(wire::SampleReply& r, const fdds::SampleInfo& info) {
  // Someone else's: the filter lets one through only when it could not decode it.
  if (r.requester_role() != who_.role || r.requester_id() != who_.id) return;
  const uint64_t owner = r.request_id() >> 56;
  if (owner != client_) {
    // A sibling client's reply is the sibling's to check; client 0 counts the
    // ones no client of this process could have asked for.
    if (client_ == 0 && owner >= g_clients.load())
      drops_.Drop("unexpected_reply",
                  "request " + std::to_string(r.request_id()) + " (no such client)");
    return;
  }
  if (!OfRun(r.header(), who_.run_id, &drops_)) return;
  if (!FromItsIdentity(identities_, r.header(), info, &drops_)) return;
  Batch b;
  std::string kind, detail;
  if (!ReplyToBatch(r, num_tasks_.load(), &b, &kind, &detail)) {
    drops_.Drop(kind, "request " + std::to_string(r.request_id()) + ": " + detail);
    return;
  }
  std::lock_guard<std::mutex> lock(mu_);
  if (outstanding_.erase(r.request_id()) == 0) {
    drops_.Drop("unexpected_reply", "request " + std::to_string(r.request_id()));
    return;
  }
  ready_.push_back(std::move(b));
  ++received_;
  cv_.notify_all();
}

void SampleClient::TopUpLocked() {
  const auto now = std::chrono::steady_clock::now();
  // Forget requests that went unanswered for too long; they are re-asked below.
  for (auto it = outstanding_.begin(); it != outstanding_.end();) {
    it = (now - it->second > resend_after_) ? outstanding_.erase(it) : std::next(it);
  }
  while (static_cast<int>(outstanding_.size() + ready_.size()) < depth_) {
    wire::SampleRequest r;
    FillHeader(who_, ++seq_, 0, &r.header());
    const uint64_t id = next_request_++;
    r.request_id(id);
    r.batch_size(batch_size_);
    r.table(table_);
    r.task(-1);
    r.demo_count(std::min(demo_count_, batch_size_));
    outstanding_[id] = now;
    requests_.Write(r);
  }
}

bool SampleClient::Next(Batch* out, std::chrono::milliseconds timeout) {
  std::unique_lock<std::mutex> lock(mu_);
  TopUpLocked();
  if (ready_.empty()) ++waits_;
  const auto until = std::chrono::steady_clock::now() + timeout;
  while (ready_.empty()) {
    if (cv_.wait_until(lock, std::min(until, std::chrono::steady_clock::now() + resend_after_)) ==
            std::cv_status::timeout &&
        std::chrono::steady_clock::now() >= until) {
      return false;
    }
    TopUpLocked();
  }
  *out = std::move(ready_.front());
  ready_.pop_front();
  TopUpLocked();
  return true;
}

void SampleClient::set_table(const std::string& table) {
  std::lock_guard<std::mutex> lock(mu_);
  table_ = table;
}

void SampleClient::set_demo_count(uint32_t n) {
  std::lock_guard<std::mutex> lock(mu_);
  demo_count_ = n;
}

uint64_t SampleClient::received() const {
  std::lock_guard<std::mutex> lock(mu_);
  return received_;
}

uint64_t SampleClient::waits() const {
  std::lock_guard<std::mutex> lock(mu_);
  return waits_;
}

}  // namespace mtq::dds
