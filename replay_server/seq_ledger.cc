#include "replay_server/seq_ledger.h"

#include <algorithm>
#include <vector>

namespace mtq::replay {

bool SeqLedger::IsNew(uint32_t actor, uint64_t first_seq) const {
  return accounts_.find({actor, first_seq}) == accounts_.end();
}

storage::SeqAccount& SeqLedger::AccountOf(uint32_t actor, uint64_t first_seq) {
  auto [it, added] = accounts_.try_emplace({actor, first_seq});
  if (added) it->second.next_seq = first_seq;
  return it->second;
}

void SeqLedger::Start(const storage::IncarnationStart& start) {
  AccountOf(start.actor, start.first_seq);
}

void SeqLedger::Record(uint32_t actor, uint64_t first_seq, uint64_t seq, bool accepted) {
  storage::SeqAccount* a = nullptr;
  if (first_seq != 0 && first_seq <= seq) {
    a = &AccountOf(actor, first_seq);
  } else {
    // The newest incarnation of this actor that starts at or below seq.
    auto it = accounts_.upper_bound({actor, seq});
    a = it != accounts_.begin() && std::prev(it)->first.first == actor ? &std::prev(it)->second
                                                                       : &AccountOf(actor, seq);
  }
  if (seq < a->next_seq) return;  // counted already
  a->gaps += seq - a->next_seq;
  a->next_seq = seq + 1;
  ++(accepted ? a->accepted : a->rejected);
}

SeqLedger::Totals SeqLedger::totals() const {
  Totals t;
  for (const auto& [key, a] : accounts_) {
    t.accepted += a.accepted;
    t.rejected += a.rejected;
    t.gaps += a.gaps;
  }
  return t;
}

Json SeqLedger::ToJson() const {
  const Totals t = totals();
  // The newest kListed by first_seq (a time, RestartSafeSeqBase), then in key order.
  std::vector<const storage::SeqAccounts::value_type*> newest;
  for (const auto& entry : accounts_) newest.push_back(&entry);
  if (newest.size() > kListed) {
    std::nth_element(
        newest.begin(), newest.begin() + kListed, newest.end(),
        [](const auto* x, const auto* y) { return x->first.second > y->first.second; });
    newest.resize(kListed);
    std::sort(newest.begin(), newest.end(),
              [](const auto* x, const auto* y) { return x->first < y->first; });
  }
  Json incarnations = Json::array();
  for (const auto* entry : newest) {
    const auto& [key, a] = *entry;
    incarnations.push_back({{"actor", key.first},
                            {"first_seq", key.second},
                            {"next_seq", a.next_seq},
                            {"accepted", a.accepted},
                            {"rejected", a.rejected},
                            {"gaps", a.gaps}});
  }
  return Json{{"accepted", t.accepted},
              {"rejected", t.rejected},
              {"gaps", t.gaps},
              {"incarnations", incarnations},
              {"incarnations_total", accounts_.size()},
              {"incarnations_omitted", accounts_.size() - newest.size()}};
}

}  // namespace mtq::replay
